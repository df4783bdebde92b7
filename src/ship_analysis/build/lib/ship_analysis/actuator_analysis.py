"""What the actuators of an actuated run did, from its bag alone (rosbags, no DDS).

An actuated run (plant control_input 'actuators') records, per step k stamped t_k, what the
controller commanded (control/actuation: one value per channel, the residual per row, the
count of force variables at a bound) and what the plant's actuators delivered
(actuators/delivered: one joint per actuator, angle as position, thrust as effort).  From
them, per channel of the actuator set:

- the bounds held (the largest excursion beyond them; 0 when held);
- saturation time: simulated seconds with the delivered value at a bound;
- command - delivered (RMS): what the lag and the rate limit held back;
- thrust channels: the impulse (integral of |T| dt, N s) and, for propellers with a
  diameter, the ideal (actuator-disc) energy, the integral of T^1.5 / sqrt(2 rho A) dt at
  bollard, the least power a thrust T can cost (Carlton 2019, "Marine Propellers and
  Propulsion", ch. 8), J;
- angle channels: the travel, the integral of |d angle / dt| dt (rad), what the steering
  gear and fin actuators wear.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from ship_plant.actuators import ActuatorSet, load_actuator_set

from .analysis import legend, save_figure

DELIVERED_TOPIC = "actuators/delivered"  # ship_plant.plant_node.ACTUATOR_STATE_TOPIC
ACTUATION_TOPIC = "control/actuation"  # ship_controller.controller_node.ACTUATION_TOPIC
NS_PER_S = 1e9


@dataclass
class ActuatorRun:
    """Per step, in the order of the actuator set's channels."""

    t: np.ndarray  # (n,) s, the delivered values' stamps
    delivered: np.ndarray  # (n, n_channels)
    command_t: np.ndarray  # (m,) s
    commands: np.ndarray  # (m, n_channels)
    residual_labels: list[str]
    residuals: np.ndarray  # (m, rows)


def read_actuators(bag: Path, actuators: ActuatorSet, namespace: str = "/ship") -> ActuatorRun | None:
    """The actuator series of a bag, or None if the run had no actuators.  Commands and
    residuals come from the project's controller (control/actuation); with another
    controller they are empty and only what was delivered is analysed."""
    delivered_topic = f"{namespace}/{DELIVERED_TOPIC}"
    actuation_topic = f"{namespace}/{ACTUATION_TOPIC}"
    t, delivered, command_t, commands, residuals = [], [], [], [], []
    labels: list[str] = []
    with AnyReader([Path(bag)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        wanted = [c for c in reader.connections if c.topic in (delivered_topic, actuation_topic)]
        if not any(c.topic == delivered_topic for c in wanted):  # also never connections=[] (all)
            return None
        seen: set[tuple[str, int]] = set()
        for connection, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic == delivered_topic:
                stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                if (connection.topic, stamp) in seen:
                    continue  # the first of a step, as the plant applies
                seen.add((connection.topic, stamp))
                index = {name: i for i, name in enumerate(msg.name)}
                row = [
                    (msg.effort if c.quantity == "thrust" else msg.position)[index[c.actuator]]
                    for c in actuators.channels
                ]
                t.append(stamp / NS_PER_S)
                delivered.append(row)
            else:
                labels = msg.layout.dim[0].label.split(",")
                data = np.asarray(msg.data, dtype=float)
                n = actuators.n_channels
                command_t.append(data[0])
                commands.append(data[1 : 1 + n])
                residuals.append(data[1 + n : -1])
    n = actuators.n_channels
    return ActuatorRun(
        np.array(t),
        np.array(delivered).reshape(-1, n),
        np.array(command_t),
        np.array(commands).reshape(-1, n),
        [label.removeprefix("residual_") for label in labels[1 + n : -1]],
        # a stranger's controller publishes no control/actuation: no commands nor residuals then
        np.array(residuals).reshape(len(command_t), -1) if residuals else np.zeros((0, 0)),
    )


def actuator_metrics(run: ActuatorRun, actuators: ActuatorSet, rho: float = 1000.0) -> dict:
    """metrics.json's "actuators": per channel (see the module docstring) and per residual row."""
    dt = float(np.median(np.diff(run.t))) if len(run.t) > 1 else 0.0
    out: dict[str, dict] = {}
    common = np.intersect1d(np.round(run.t, 9), np.round(run.command_t, 9))
    at_delivered = np.isin(np.round(run.t, 9), common)
    at_command = np.isin(np.round(run.command_t, 9), common)
    for i, c in enumerate(actuators.channels):
        d = run.delivered[:, i]
        span = max(c.maximum - c.minimum, 1e-300)
        beyond = max(float(np.max(d - c.maximum, initial=0.0)), float(np.max(c.minimum - d, initial=0.0)))
        at_bound = (np.abs(d - c.maximum) <= 1e-9 * span) | (np.abs(d - c.minimum) <= 1e-9 * span)
        gap = run.commands[at_command, i] - d[at_delivered]
        entry = {
            "minimum": c.minimum,
            "maximum": c.maximum,
            "delivered_min": float(d.min(initial=math.inf)),
            "delivered_max": float(d.max(initial=-math.inf)),
            "beyond_bounds": beyond,
            "saturated_time_s": float(np.count_nonzero(at_bound) * dt),
            # None: no control/actuation in the bag (another controller)
            "command_minus_delivered_rms": float(np.sqrt(np.mean(gap**2))) if gap.size else None,
        }
        if c.quantity == "thrust":
            entry["impulse_Ns"] = float(np.sum(np.abs(d)) * dt)
            actuator = next(a for a in actuators.actuators if a.name == c.actuator)
            if actuator.propeller_diameter:
                disc = math.pi * actuator.propeller_diameter**2 / 4.0
                entry["ideal_energy_J"] = float(np.sum(np.abs(d) ** 1.5) / math.sqrt(2.0 * rho * disc) * dt)
        else:
            entry["travel_rad"] = float(np.sum(np.abs(np.diff(d))))
        out[c.name] = entry
    rows = {
        label: {
            "max_abs": float(np.max(np.abs(run.residuals[:, j]), initial=0.0)),
            "rms": float(np.sqrt(np.mean(run.residuals[:, j] ** 2))) if len(run.residuals) else 0.0,
        }
        for j, label in enumerate(run.residual_labels)
    }
    return {"channels": out, "residual": rows, "steps": len(run.t), "source": actuators.source}


def actuator_file_of(bag: Path) -> str | None:
    """The actuator file the controller named on /diagnostics (actuation.actuator_file), if any."""
    with AnyReader([Path(bag)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        wanted = [c for c in reader.connections if c.topic == "/diagnostics"]
        if not wanted:  # rosbags reads EVERY message for connections=[]
            return None
        for connection, _, raw in reader.messages(connections=wanted):
            for status in reader.deserialize(raw, connection.msgtype).status:
                for kv in status.values:
                    if kv.key == "actuation.actuator_file":
                        return kv.value
    return None


def bag_actuator_metrics(bag: Path, actuator_file: str | None = None) -> dict | None:
    """actuator_metrics of a bag, None if it has no actuators; the actuator set is the one the
    run's controller named (actuator_file_of), else actuator_file (empty: the catamaran's)."""
    named = actuator_file_of(bag)
    actuators = load_actuator_set(named if named and Path(named).exists() else actuator_file)
    run = read_actuators(bag, actuators)
    return None if run is None else actuator_metrics(run, actuators)


def plot_actuators(bag: Path, out_dir: Path, actuator_file: str | None = None) -> list[Path]:
    """actuators.png: each channel's command and delivered value against its bounds."""
    named = actuator_file_of(bag)
    actuators = load_actuator_set(named if named and Path(named).exists() else actuator_file)
    run = read_actuators(bag, actuators)
    if run is None:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = actuators.n_channels
    fig, axes = plt.subplots(n, 1, figsize=(9, 1.9 * n), sharex=True)
    for ax, (i, c) in zip(np.atleast_1d(axes), enumerate(actuators.channels), strict=True):
        scale, unit = (1e-3, "kN") if c.quantity == "thrust" else (180.0 / math.pi, "deg")
        ax.plot(run.command_t, run.commands[:, i] * scale, lw=0.6, color="0.6", label="command")
        ax.plot(run.t, run.delivered[:, i] * scale, lw=1.0, label="delivered")
        for bound in (c.minimum, c.maximum):
            ax.axhline(bound * scale, color="r", lw=0.6, ls="--")
        ax.set_ylabel(f"{c.name}\n({unit})", fontsize=8)
    legend(np.atleast_1d(axes)[0], loc="upper right", fontsize=7)
    np.atleast_1d(axes)[-1].set_xlabel("t (s)")
    out_dir.mkdir(parents=True, exist_ok=True)
    return [save_figure(fig, out_dir / "actuators.png")]


def add_actuator_analysis(bag: Path, metrics_path: Path, figures_dir: Path) -> list[Path]:
    """For an actuated run: metrics.json's "actuators" and actuators.png; [] for any other."""
    import json

    summary = bag_actuator_metrics(bag)
    if summary is None:
        return []
    data = json.loads(metrics_path.read_text())
    data["actuators"] = summary
    metrics_path.write_text(json.dumps(data, indent=2) + "\n")
    return plot_actuators(bag, figures_dir)
