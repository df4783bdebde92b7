"""Analysis of a run from its bag alone (rosbags, no DDS): arrays, metrics, the paper's figures.

What the analysis uses is what the plant applied.  A bag records every message on the
run's topics, also what strangers published: NaN or huge wrenches, stamps that are no
step (2^31 s), wrong frame ids, second answers to a step.  read_bag keeps

- odometry that is finite, in the frames of the run (the most common frame_id and
  child_frame_id pair), once per stamp: these stamps are the steps;
- the control and disturbance wrenches the plant says it accepted, at a step
  (plant/accepted_wrenches, ship_graph.topics.ACCEPTED_WRENCH_LABELS): a client's messages
  cannot show which of two stamped alike the plant refused by its stamp; after the last of
  them, the answers to the last odometry (the last valid one) and, if the plant was killed,
  the steps since its last message by the rule that follows.  In a bag without
  that topic (older runs): wrenches that the plant would accept
  (ship_graph.messages.wrench_rejection: frame id = the odometry's child_frame_id, finite,
  every component within max_abs_wrench), stamped at a step, and per topic only the first
  of a step (the plant applies the first valid wrench of a step; later ones are
  duplicates).  Either way the clients' wrenches it would not take are counted in skipped;
- constraint errors that are finite, stamped (data[0]) at a step, the first per step;
- the analysis messages (control/analysis: Q^c, Q^u, the constraint errors; disturbance/
  analysis: wind, waves; one std_msgs/Float64MultiArray per node and step, labelled in
  layout.dim[0].label) under the same rules: finite, at a step, the first per step, every
  wrench component within max_abs_wrench, the labels of the topic's first message.  Their
  wrench parts ({part}_fx .. {part}_mz) become the series `control/constraint_wrench`,
  `control/uncertainty_wrench`, `disturbance/wind_wrench`, `disturbance/wave_wrench` (the
  names of the topics they were published on before), the rest the constraint errors.
  Bags of the older topics are read as before;

and counts the rest per topic and reason in RunData.skipped (metrics.json "skipped").

A run of the controller's `path` group (ship_controller.path) is analysed against its curve:
the controller names the curve, speed and direction in its /diagnostics status (hardware_id
ship_controller, published at its first step and once per simulated second), so the bag
alone says what was sailed.  From it: the cross-track error (the distance to the curve, by
projection onto it, not |f|), the heading error against the unit tangent, the speed along
the path, the distance sailed (metrics.json "path", "cross_track_error", ...).  Bags
without it (older runs, the paper's scenarios) are analysed as before.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

NS_PER_S = 1e9
MAX_ABS_WRENCH = 1e8  # N, N m: the plant's default max_abs_wrench (ship_plant.plant_node)
ANALYSIS_SUFFIX = "/analysis"  # control/analysis, disturbance/analysis
WRENCH_LABELS = ("fx", "fy", "fz", "mx", "my", "mz")  # a wrench part's labels: {part}_fx, ...


def analysis_columns(labels: list[str]) -> tuple[list[tuple[str, int]], list[int]]:
    """The wrench parts [(part, first column)] and the other columns of an analysis message's labels
    (after stamp_s): six consecutive labels {part}_fx .. {part}_mz are a wrench part."""
    parts: list[tuple[str, int]] = []
    rest: list[int] = []
    i = 0
    while i < len(labels):
        part = labels[i][: -len("_fx")] if labels[i].endswith("_fx") else None
        if part and labels[i : i + 6] == [f"{part}_{c}" for c in WRENCH_LABELS]:
            parts.append((part, i))
            i += 6
        else:
            rest.append(i)
            i += 1
    return parts, rest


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
    skipped: dict[str, dict[str, int]] = field(default_factory=dict)  # topic -> reason -> messages
    # topic -> messages DDS reported lost before they reached the recorder: gaps in the bag
    lost: dict[str, int] = field(default_factory=dict)
    # the controller's path group from its /diagnostics: curve, speed, direction, speed_constraint
    path: dict | None = None


def _stamp_ns(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def rejection_key(reason: str) -> str:
    """A short key for a reason of the plant's wrench_rejection (the reason itself if unknown)."""
    for prefix, key in (
        ("frame_id", "wrong_frame_id"),
        ("non-finite", "non_finite"),
        ("component beyond", "beyond_max_abs_wrench"),
    ):
        if reason.startswith(prefix):
            return key
    return reason


def read_actuation(bag: Path) -> tuple[np.ndarray, np.ndarray]:
    """control/actuation of a run through real actuators (controller_node's, the baseline node's):
    (stamp_s (n,), the saturated force variables of each step (n,)); empty arrays without it."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    t, saturated = [], []
    with AnyReader([Path(bag)], default_typestore=typestore) as reader:
        wanted = [c for c in reader.connections if c.topic.endswith("control/actuation")]
        for connection, _, raw in reader.messages(connections=wanted) if wanted else ():
            data = reader.deserialize(raw, connection.msgtype).data
            if len(data) >= 2:
                t.append(float(data[0]))
                saturated.append(float(data[-1]))
    return np.array(t), np.array(saturated)


def read_bag(bag: Path, name: str | None = None, max_abs_wrench: float = MAX_ABS_WRENCH) -> RunData:
    """Everything the analysis needs from a bag, by topic name (namespace stripped), what the
    plant applied only (see the module's docstring)."""
    # The plant's own check.  It lives in ship_graph.messages, which imports rclpy (the
    # module only: no context, no DDS); imported here so that plotting needs no rclpy.
    from ship_graph.messages import wrench_rejection
    from ship_graph.topics import ACCEPTED_INPUTS, ACCEPTED_WRENCH_LABELS, ACCEPTED_WRENCHES_TOPIC

    accepted_suffix, accepted_labels = "/" + ACCEPTED_WRENCHES_TOPIC, list(ACCEPTED_WRENCH_LABELS)

    typestore = get_typestore(Stores.ROS2_JAZZY)
    odom: list[tuple[str, int, tuple[str, str], list[float]]] = []
    errors: list[tuple[str, float, list[str], np.ndarray]] = []
    analysis: list[tuple[str, float, list[str], np.ndarray]] = []
    wrench_msgs: list[tuple[str, object, np.ndarray]] = []
    accepted: list[np.ndarray] = []  # the plant's rows of the wrenches it accepted, if it sent them
    counts: dict[str, int] = {}
    skipped: dict[str, Counter] = {}
    path: dict | None = None

    def skip(topic: str, reason: str) -> None:
        skipped.setdefault(topic, Counter())[reason] += 1

    with AnyReader([Path(bag)], default_typestore=typestore) as reader:
        for connection in reader.connections:
            counts[connection.topic] = counts.get(connection.topic, 0) + connection.msgcount
        wanted = [
            c
            for c in reader.connections
            if c.topic.endswith(("/odom", "wrench", "constraint_errors", ANALYSIS_SUFFIX, accepted_suffix))
            or c.topic == "/diagnostics"
        ]
        # rosbags reads EVERY message for connections=[]: a bag with none of these topics reads none
        for connection, _, raw in reader.messages(connections=wanted) if wanted else ():
            msg = reader.deserialize(raw, connection.msgtype)
            topic = connection.topic
            if topic == "/diagnostics":
                if path is None:
                    path = _path_of_diagnostics(msg)
                continue
            if topic.endswith(accepted_suffix):
                width = len(accepted_labels)
                if (
                    msg.layout.dim
                    and msg.layout.dim[0].label.split(",") == accepted_labels
                    and len(msg.data) == msg.layout.dim[0].size * width
                ):
                    accepted.append(np.asarray(msg.data, dtype=float).reshape(-1, width))
                else:
                    skip(topic, "malformed")
                continue
            if topic.endswith("/odom"):
                p, q = msg.pose.pose.position, msg.pose.pose.orientation
                v, w = msg.twist.twist.linear, msg.twist.twist.angular
                values = [p.x, p.y, p.z, q.w, q.x, q.y, q.z, v.x, v.y, v.z, w.x, w.y, w.z]
                odom.append((topic, _stamp_ns(msg.header), (msg.header.frame_id, msg.child_frame_id), values))
            elif topic.endswith("constraint_errors"):
                if not msg.layout.dim or len(msg.data) < 1:
                    skip(topic, "malformed")
                    continue
                labels = msg.layout.dim[0].label.split(",")[1:]
                errors.append((topic, float(msg.data[0]), labels, np.asarray(msg.data[1:], dtype=float)))
            elif topic.endswith(ANALYSIS_SUFFIX):
                labels = msg.layout.dim[0].label.split(",") if msg.layout.dim else []
                if not labels or labels[0] != "stamp_s" or len(labels) != len(msg.data):
                    skip(topic, "malformed")
                    continue
                values = np.asarray(msg.data[1:], dtype=float)
                analysis.append((topic, float(msg.data[0]), labels[1:], values))
            else:
                f, tq = msg.wrench.force, msg.wrench.torque
                wrench_msgs.append((topic, msg, np.array([f.x, f.y, f.z, tq.x, tq.y, tq.z])))

    # odometry: the steps
    frames = Counter(pair for _, _, pair, values in odom if all(math.isfinite(x) for x in values))
    run_frames = frames.most_common(1)[0][0] if frames else None
    steps: dict[int, list[float]] = {}
    for topic, stamp, pair, values in odom:
        if not all(math.isfinite(x) for x in values):
            skip(topic, "non_finite")
        elif pair != run_frames:
            skip(topic, "wrong_frame_id")
        elif stamp in steps:
            skip(topic, "duplicate")
        else:
            steps[stamp] = values
    if not steps:
        raise ValueError(f"bag {bag}: no odometry recorded")
    body_frame_id = run_frames[1]

    wrench: dict[str, tuple[list, list]] = {}
    taken: set[tuple[str, int]] = set()
    for topic, msg, values in wrench_msgs:
        reason = wrench_rejection(msg, values, body_frame_id, max_abs_wrench)
        stamp = _stamp_ns(msg.header)
        if reason is not None:
            skip(topic, rejection_key(reason))
        elif stamp not in steps:
            skip(topic, "no_matching_step")
        elif (topic, stamp) in taken:
            skip(topic, "duplicate")
        else:
            taken.add((topic, stamp))
            times, rows = wrench.setdefault(topic.split("/", 2)[-1], ([], []))  # e.g. control/wrench
            times.append(stamp / NS_PER_S)
            rows.append(values)

    if accepted:  # what the plant says it applied replaces the first valid wrench of each step
        last_step = max(steps)
        last_answers = [  # the clients' valid answers to the last odometry, in the order they came
            (topic.split("/", 2)[-1], v)
            for topic, msg, v in wrench_msgs
            if _stamp_ns(msg.header) == last_step
            and wrench_rejection(msg, v, body_frame_id, max_abs_wrench) is None
        ]
        _take_accepted(wrench, np.concatenate(accepted), steps, last_answers, ACCEPTED_INPUTS)

    err_t, err_v, labels = [], [], []
    for topic, stamp_s, these_labels, values in errors:
        stamp = round(stamp_s * NS_PER_S) if math.isfinite(stamp_s) else None
        if stamp is None or not np.all(np.isfinite(values)):
            skip(topic, "non_finite")
        elif stamp not in steps:
            skip(topic, "no_matching_step")
        elif (topic, stamp) in taken:
            skip(topic, "duplicate")
        elif labels and (these_labels != labels or len(values) != len(err_v[0])):
            skip(topic, "malformed")
        else:
            taken.add((topic, stamp))
            labels = these_labels
            err_t.append(stamp / NS_PER_S)
            err_v.append(values)

    first_labels: dict[str, list[str]] = {}
    for topic, stamp_s, these_labels, values in analysis:
        stamp = round(stamp_s * NS_PER_S) if math.isfinite(stamp_s) else None
        parts, rest = analysis_columns(these_labels)
        if stamp is None or not np.all(np.isfinite(values)):
            skip(topic, "non_finite")
        elif any(np.any(np.abs(values[i : i + 6]) > max_abs_wrench) for _, i in parts):
            skip(topic, "beyond_max_abs_wrench")
        elif stamp not in steps:
            skip(topic, "no_matching_step")
        elif (topic, stamp) in taken:
            skip(topic, "duplicate")
        elif first_labels.setdefault(topic, these_labels) != these_labels or (
            rest and labels and [these_labels[i] for i in rest] != labels
        ):
            skip(topic, "malformed")
        else:
            taken.add((topic, stamp))
            node = topic.split("/", 2)[-1].rsplit("/", 1)[0]  # /ship/control/analysis -> control
            for part, i in parts:
                times, rows = wrench.setdefault(f"{node}/{part}_wrench", ([], []))
                times.append(stamp / NS_PER_S)
                rows.append(values[i : i + 6])
            if rest:
                labels = [these_labels[i] for i in rest]
                err_t.append(stamp / NS_PER_S)
                err_v.append(values[rest])

    def series(t, v) -> Series:
        order = np.argsort(t, kind="stable")
        return Series(np.asarray(t)[order], np.asarray(v, dtype=float)[order])

    return RunData(
        name=name or Path(bag).parent.name,
        odom=series([s / NS_PER_S for s in steps], list(steps.values())),
        constraint_errors=series(err_t, err_v) if err_t else None,
        constraint_labels=labels,
        wrenches={k: series(*tv) for k, tv in wrench.items()},
        counts=counts,
        skipped={topic: dict(sorted(c.items())) for topic, c in sorted(skipped.items())},
        lost=_lost_in_recording(Path(bag)),
        path=path,
    )


def _take_accepted(wrench: dict, rows: np.ndarray, steps: dict, last_answers: list, inputs) -> None:
    """Replace wrench[f"{input}/wrench"] (the first valid client message of each step) by the rows
    the plant accepted (ACCEPTED_WRENCH_LABELS: stamp_s, input index, six components).

    After its last accepted row: up to a diagnostics period more if it was killed (the first
    valid of each step, as before), and the answer to the last odometry, never applied but the
    control's last command, as the in-process engine records it: the last valid one stamped so
    (a wrench sent early for that step came before it)."""
    last_s = max(steps) / NS_PER_S
    for index, name in enumerate(inputs):
        key = f"{name}/wrench"
        mine = rows[(rows[:, 1] == index) & np.isin(np.round(rows[:, 0] * NS_PER_S), list(steps))]
        if not len(mine):
            continue
        after = [(t, v) for t, v in zip(*wrench.get(key, ([], [])), strict=True) if mine[-1, 0] < t < last_s]
        final = [v for topic, v in last_answers if topic == key]
        if final and mine[-1, 0] < last_s:
            after.append((last_s, final[-1]))
        wrench[key] = ([*mine[:, 0], *(t for t, _ in after)], [*mine[:, 2:], *(v for _, v in after)])


def _lost_in_recording(bag: Path) -> dict[str, int]:
    """The recorder's count of messages that never reached it (metadata.yaml's custom_data)."""
    import yaml

    from ship_graph.topics import LOST_MESSAGES_KEY  # with rclpy's QoS: imported when reading a bag

    try:
        info = yaml.safe_load((bag / "metadata.yaml").read_text(encoding="utf-8"))
        custom = info["rosbag2_bagfile_information"].get("custom_data") or {}
        counts = json.loads(custom.get(LOST_MESSAGES_KEY, "{}"))
        return {str(topic): int(n) for topic, n in counts.items()}
    except (OSError, yaml.YAMLError, KeyError, TypeError, AttributeError, ValueError):
        return {}  # no metadata.yaml, or none of ours: nothing said lost


CONTROLLER_HARDWARE_ID = "ship_controller"  # ship_controller.controller_node.DIAGNOSTICS_HARDWARE_ID


def _path_of_diagnostics(msg) -> dict | None:
    """The path group a controller's /diagnostics status names, if it names one."""
    for status in msg.status:
        if status.hardware_id != CONTROLLER_HARDWARE_ID:
            continue
        values = {kv.key: kv.value for kv in status.values}
        if values.get("path.curve"):
            try:
                return {
                    "curve": values["path.curve"],
                    "speed": float(values.get("path.speed", "nan")),
                    "direction": int(values.get("path.direction", "1")),
                    "speed_constraint": values.get("path.speed_constraint", ""),
                }
            except ValueError:
                return None
    return None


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
        "skipped": run.skipped,  # topic -> reason -> messages not used (not what the plant applied)
        "lost_in_recording": run.lost,  # topic -> messages that never reached the recorder
    }
    if run.constraint_errors is not None:
        t, v = run.constraint_errors.t, run.constraint_errors.values
        late = t >= t[0] + 0.75 * (t[-1] - t[0])
        for i, label in enumerate(run.constraint_labels):
            if label in SOLVER_LABELS:
                e = v[:, i]
                worst = np.min if label == "conditioning" else np.max
                out[f"constraint_{label}"] = {"worst": float(worst(e)), "late_worst": float(worst(e[late]))}
                continue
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
    if run.path is not None:
        out.update(path_metrics(run))
    return out


# the controller's values after the constraints' pairs in control/constraint_errors
SOLVER_LABELS = ("conditioning", "residual")


@dataclass
class PathTrack:
    t: np.ndarray  # s
    xy: np.ndarray  # (n, 2) NED m
    cross_track: np.ndarray  # signed distance to the curve (sign of f), m
    heading_error: np.ndarray  # psi_t - psi in (-pi, pi], rad
    along_path_speed: np.ndarray  # t . p_dot, m/s
    roll: np.ndarray  # phi, rad


def path_track(run: RunData) -> PathTrack:
    """The track of a path run against its curve (run.path), from the odometry alone."""
    from ship_controller.path import cross_track_error, heading_error, unit_tangent
    from ship_plant.kinematics import quaternion_to_euler, quaternion_to_rotation
    from ship_recorder.frames import path_function  # the curve as the recorder draws it (controller's parser)

    f, gradient = path_function(run.path["curve"])
    v = run.odom.values
    x, y = v[:, 0], v[:, 1]
    euler = quaternion_to_euler(v[:, 3:7])
    p_dot = np.einsum("nij,nj->ni", quaternion_to_rotation(v[:, 3:7]), v[:, 7:10])
    tx, ty = unit_tangent(*gradient(x, y), run.path["direction"])
    return PathTrack(
        t=run.odom.t,
        xy=v[:, :2],
        cross_track=cross_track_error(f, gradient, x, y),
        heading_error=heading_error(gradient, x, y, euler[:, 2], run.path["direction"]),
        along_path_speed=tx * p_dot[:, 0] + ty * p_dot[:, 1],
        roll=euler[:, 0],
    )


def path_metrics(run: RunData) -> dict:
    """Cross-track and heading errors, speed along the path, distance sailed, |Q^c| and |Q^u|."""
    track = path_track(run)
    t = track.t
    late = t >= t[0] + 0.75 * (t[-1] - t[0])

    def error(e: np.ndarray) -> dict:
        return {
            "rms": float(np.sqrt(np.mean(e**2))),
            "final": float(e[-1]),
            "late_max_abs": float(np.abs(e[late]).max()),
            "settling_time_s": settling_time(t, e),
        }

    speed = run.path["speed"]
    distance = float(np.sum(np.hypot(*np.diff(track.xy, axis=0).T)))
    summary = {
        **run.path,
        "distance_sailed_m": distance,
        "duration_s": float(t[-1] - t[0]),
        "along_path_speed_mean_m_s": float(np.mean(track.along_path_speed)),
        "along_path_speed_late_mean_m_s": float(np.mean(track.along_path_speed[late])),
        "cross_track_late_max_abs_m": float(np.abs(track.cross_track[late]).max()),
        "heading_late_max_abs_rad": float(np.abs(track.heading_error[late]).max()),
        "roll_late_max_abs_rad": float(np.abs(track.roll[late]).max()),
    }
    for key, name in (
        ("control/constraint_wrench", "constraint"),
        ("control/uncertainty_wrench", "uncertainty"),
    ):
        if key in run.wrenches:
            w = run.wrenches[key].values
            for part, columns in (
                ("force_N", slice(0, 3)),
                ("moment_Nm", slice(3, 6)),
                ("wrench", slice(0, 6)),
            ):
                norm = np.linalg.norm(w[:, columns], axis=1)
                summary[f"{name}_{part}_peak"] = float(norm.max())
                summary[f"{name}_{part}_rms"] = float(np.sqrt(np.mean(norm**2)))
    return {
        "path": summary,
        "cross_track_error": error(track.cross_track),
        "heading_angle_error": error(track.heading_error),
        "along_path_speed_error": error(track.along_path_speed - speed),
    }


def write_metrics(run: RunData, out_dir: Path) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "metrics.json"
    path.write_text(json.dumps(metrics(run), indent=2) + "\n")
    return path


def save_figure(fig, path: Path) -> Path:
    """Every figure of the analysis, the sweep report and the actuators the same way: laid out,
    110 dpi, closed (matplotlib keeps open figures)."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


COORDINATES = ["X (N)", "Y (N)", "Z (N)", "K (N m)", "M (N m)", "N (N m)"]


def legend(ax, **options) -> None:
    """ax.legend(**options) if anything on ax is labelled: matplotlib warns on stderr otherwise
    (a run whose controller is a program of yours has no Q^c or Q^u to draw)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**options)


def plot_runs(runs: list[RunData], out_dir: Path) -> list[Path]:
    """The paper's figures for one run, or overlaid for several."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    def save(fig, name: str) -> None:
        written.append(save_figure(fig, out_dir / name))

    # Figs. 5, 9, 10: the path in the x-y plane against the curve (y = x^2 unless the bag names one)
    fig, ax = plt.subplots(figsize=(6, 5))
    curves = {r.path["curve"] for r in runs if r.path is not None}
    xy = np.concatenate([r.odom.values[:, :2] for r in runs])
    if curves:
        from ship_recorder.frames import path_points

        low, high = xy.min(axis=0), xy.max(axis=0)
        half = 0.5 * float(np.max(high - low)) + 3.0
        for i, curve in enumerate(sorted(curves)):
            pieces = path_points(curve, 0.5 * (low + high), half, max(half / 300.0, 0.01))
            for j, piece in enumerate(pieces):
                label = f"curve {curve} = 0" if j == 0 else None
                ax.plot(piece[:, 0], piece[:, 1], "k--" if i == 0 else "k:", lw=1, label=label)
        margin = 0.05 * float(np.max(high - low)) + 1.0
        ax.set(xlim=(low[0] - margin, high[0] + margin), ylim=(low[1] - margin, high[1] + margin))
    else:
        grid = np.linspace(xy[:, 0].min() - 0.2, xy[:, 0].max() + 0.2, 200)
        ax.plot(grid, grid**2, "k--", lw=1, label="constraint y = x²")
    for r in runs:
        ax.plot(r.odom.values[:, 0], r.odom.values[:, 1], label=r.name)
        ax.plot(r.odom.values[0, 0], r.odom.values[0, 1], "o", color=ax.lines[-1].get_color())
    title = "Path sailed over the curve" if curves else "Path in the x-y plane (Figs. 5, 9, 10)"
    ax.set(xlabel="x, north (m)", ylabel="y, east (m)", title=title)
    legend(ax)
    save(fig, "path.png")

    # path runs: cross-track and heading errors against the curve, speed along it
    with_path = [r for r in runs if r.path is not None]
    if with_path:
        fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
        for r in with_path:
            track = path_track(r)
            axes[0].semilogy(track.t, np.abs(track.cross_track) + 1e-16, label=r.name)
            axes[1].semilogy(track.t, np.abs(track.heading_error) + 1e-16, label=r.name)
            axes[2].plot(track.t, track.along_path_speed, label=r.name)
        axes[0].set(ylabel="|cross-track error| (m)", title="Sailing the curve")
        axes[1].set(ylabel="|heading error| (rad)")
        axes[2].set(xlabel="t (s)", ylabel="speed along the path (m/s)")
        legend(axes[0])
        save(fig, "path_errors.png")

    # Figs. 6, 7, 11, 12: constraint errors
    with_errors = [r for r in runs if r.constraint_errors is not None]
    if with_errors:
        labels = [
            label
            for label in with_errors[0].constraint_labels
            if not label.endswith("_rate") and label not in SOLVER_LABELS
        ]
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
            legend(axes[i, 0])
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
        legend(axes[0, 0])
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
    legend(ax)
    save(fig, "force_norms.png")
    return written
