"""Analysis of a run from its bag alone (rosbags, no rclpy): arrays, metrics, the paper's figures."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

NS_PER_S = 1e9


@dataclass
class Series:
    t: np.ndarray  # s
    values: np.ndarray  # (n, k)


@dataclass
class RunData:
    name: str
    odom: Series  # [x y z qw qx qy qz u v w p q r]
    constraint_errors: Series | None = None  # [h0, h0_rate, h1, h1_rate, ...]
    constraint_labels: list[str] = field(default_factory=list)
    wrenches: dict[str, Series] = field(default_factory=dict)  # topic suffix -> (n, 6)
    counts: dict[str, int] = field(default_factory=dict)  # topic -> messages in the bag


def read_bag(bag: Path, name: str | None = None) -> RunData:
    """Everything the analysis needs from a bag, by topic name (namespace stripped)."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    odom_t, odom_v, err_t, err_v, labels = [], [], [], [], []
    wrench: dict[str, tuple[list, list]] = {}
    counts: dict[str, int] = {}
    with AnyReader([Path(bag)], default_typestore=typestore) as reader:
        for connection in reader.connections:
            counts[connection.topic] = connection.msgcount
        wanted = [c for c in reader.connections if c.topic.endswith(("/odom", "wrench", "constraint_errors"))]
        for connection, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, connection.msgtype)
            topic = connection.topic
            if topic.endswith("/odom"):
                p, q = msg.pose.pose.position, msg.pose.pose.orientation
                v, w = msg.twist.twist.linear, msg.twist.twist.angular
                odom_t.append(msg.header.stamp.sec + msg.header.stamp.nanosec / NS_PER_S)
                odom_v.append([p.x, p.y, p.z, q.w, q.x, q.y, q.z, v.x, v.y, v.z, w.x, w.y, w.z])
            elif topic.endswith("constraint_errors"):
                labels = msg.layout.dim[0].label.split(",")[1:]
                err_t.append(msg.data[0])
                err_v.append(np.asarray(msg.data[1:]))
            else:
                key = topic.split("/", 2)[-1]  # e.g. control/constraint_wrench
                f, tq = msg.wrench.force, msg.wrench.torque
                times, values = wrench.setdefault(key, ([], []))
                times.append(msg.header.stamp.sec + msg.header.stamp.nanosec / NS_PER_S)
                values.append([f.x, f.y, f.z, tq.x, tq.y, tq.z])
    if not odom_t:
        raise ValueError(f"bag {bag}: no odometry recorded")

    def series(t, v) -> Series:
        order = np.argsort(t, kind="stable")
        return Series(np.asarray(t)[order], np.asarray(v, dtype=float)[order])

    return RunData(
        name=name or Path(bag).parent.name,
        odom=series(odom_t, odom_v),
        constraint_errors=series(err_t, err_v) if err_t else None,
        constraint_labels=labels,
        wrenches={k: series(*tv) for k, tv in wrench.items()},
        counts=counts,
    )


def settling_time(t: np.ndarray, error: np.ndarray, fraction: float = 0.02) -> float | None:
    """First time after which |error| stays below `fraction` of its largest value (None: never)."""
    bound = fraction * np.abs(error).max()
    outside = np.nonzero(np.abs(error) > bound)[0]
    if len(outside) == 0:
        return float(t[0])
    return float(t[outside[-1] + 1]) if outside[-1] + 1 < len(t) else None


def metrics(run: RunData) -> dict:
    """RMS and final constraint errors, settling times, peak and RMS forces, per run."""
    out: dict = {
        "name": run.name,
        "duration_s": float(run.odom.t[-1] - run.odom.t[0]),
        "messages": run.counts,
    }
    if run.constraint_errors is not None:
        t, v = run.constraint_errors.t, run.constraint_errors.values
        late = t >= t[0] + 0.75 * (t[-1] - t[0])
        for i, label in enumerate(run.constraint_labels):
            if label.endswith("_rate"):
                continue
            e = v[:, i]
            out[f"{label}_error"] = {
                "rms": float(np.sqrt(np.mean(e**2))),
                "final": float(e[-1]),
                "late_max_abs": float(np.abs(e[late]).max()),
                "settling_time_s": settling_time(t, e),
            }
    for key, series in run.wrenches.items():
        norm = np.linalg.norm(series.values, axis=1)
        out[f"{key}_norm"] = {"peak": float(norm.max()), "rms": float(np.sqrt(np.mean(norm**2)))}
    return out


def write_metrics(run: RunData, out_dir: Path) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "metrics.json"
    path.write_text(json.dumps(metrics(run), indent=2) + "\n")
    return path


COORDINATES = ["X (N)", "Y (N)", "Z (N)", "K (N m)", "M (N m)", "N (N m)"]


def plot_runs(runs: list[RunData], out_dir: Path) -> list[Path]:
    """The paper's figures for one run, or overlaid for several."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    def save(fig, name: str) -> None:
        path = out_dir / name
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    # Figs. 5, 9, 10: the path in the x-y plane against y = x^2
    fig, ax = plt.subplots(figsize=(6, 5))
    xs = np.concatenate([r.odom.values[:, 0] for r in runs])
    grid = np.linspace(xs.min() - 0.2, xs.max() + 0.2, 200)
    ax.plot(grid, grid**2, "k--", lw=1, label="constraint y = x²")
    for r in runs:
        ax.plot(r.odom.values[:, 0], r.odom.values[:, 1], label=r.name)
        ax.plot(r.odom.values[0, 0], r.odom.values[0, 1], "o", color=ax.lines[-1].get_color())
    ax.set(xlabel="x, north (m)", ylabel="y, east (m)", title="Path in the x-y plane (Figs. 5, 9, 10)")
    ax.legend()
    save(fig, "path.png")

    # Figs. 6, 7, 11, 12: constraint errors
    with_errors = [r for r in runs if r.constraint_errors is not None]
    if with_errors:
        labels = [label for label in with_errors[0].constraint_labels if not label.endswith("_rate")]
        fig, axes = plt.subplots(len(labels), 2, figsize=(11, 3 * len(labels)), squeeze=False)
        for i, label in enumerate(labels):
            column = with_errors[0].constraint_labels.index(label)
            for r in with_errors:
                e = r.constraint_errors.values[:, column]
                axes[i, 0].plot(r.constraint_errors.t, e, label=r.name)
                axes[i, 1].semilogy(r.constraint_errors.t, np.abs(e) + 1e-16, label=r.name)
            axes[i, 0].set(
                xlabel="t (s)", ylabel=f"{label} error", title=f"Constraint '{label}' (Figs. 6-7, 11-12)"
            )
            axes[i, 1].set(xlabel="t (s)", ylabel=f"|{label} error|")
            axes[i, 0].legend()
        save(fig, "constraint_errors.png")

    # Fig. 8 and Fig. 13: Q^c and Q^u per generalised coordinate
    for key, title, name in (
        ("control/constraint_wrench", "Constraint force Q^c (Fig. 8)", "constraint_force.png"),
        ("control/uncertainty_wrench", "Uncertainty control Q^u (Fig. 13)", "uncertainty_force.png"),
        ("disturbance/wrench", "Environment loads (wind + waves)", "disturbance.png"),
    ):
        having = [r for r in runs if key in r.wrenches and np.any(r.wrenches[key].values)]
        if not having:
            continue
        fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
        for j, ax in enumerate(axes.T.ravel()):
            for r in having:
                ax.plot(r.wrenches[key].t, r.wrenches[key].values[:, j], lw=0.8, label=r.name)
            ax.set(ylabel=COORDINATES[j])
        axes[-1, 0].set(xlabel="t (s)")
        axes[-1, 1].set(xlabel="t (s)")
        axes[0, 0].legend()
        fig.suptitle(title)
        save(fig, name)

    # Fig. 14: norms of Q^c and Q^u
    fig, ax = plt.subplots(figsize=(8, 4))
    for r in runs:
        for key, style in (("control/constraint_wrench", "-"), ("control/uncertainty_wrench", "--")):
            if key in r.wrenches and np.any(r.wrenches[key].values):
                symbol = "Q^c" if "constraint" in key else "Q^u"
                ax.plot(
                    r.wrenches[key].t,
                    np.linalg.norm(r.wrenches[key].values, axis=1),
                    style,
                    label=f"‖{symbol}‖ {r.name}",
                )
    ax.set(xlabel="t (s)", ylabel="norm (N, N m)", title="‖Q^c‖ against ‖Q^u‖ (Fig. 14)", yscale="log")
    ax.legend()
    save(fig, "force_norms.png")
    return written
