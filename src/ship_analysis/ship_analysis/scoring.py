"""The benchmark's metrics of one run (`ship-sim benchmark`): one implementation for every row.

score(t, states, tau, task) takes the run's steps as the plant stepped them: t (n,), the
13-element states (n, 13) and the control wrench applied at each step (n, 6), from the
batch state of an in-process run (ship_sweep.engine) or from a bag (read_bag's odometry
and control/wrench, aligned by bag_arrays).  The task is a path (the controller's path
group: curve, speed, direction) or a set point [x, y, psi] to hold.

- cross-track error e: the distance to the curve (ship_analysis.analysis.path_track, by
  projection) or, holding a set point, the horizontal distance to it;
- heading error: against the path's unit tangent, or psi - psi_set, wrapped to (-pi, pi];
- speed error: the speed along the path - U, or the horizontal ground speed (set point: 0);
- RMS, max |.| and IAE = sum |e| dt over the whole run, and over its last quarter ("late");
- roll RMS and max |phi|; max |z| (heave from the equilibrium draught) and max |theta| (pitch):
  how far the 6-DOF run is from a 3-DOF one (the paper's Fig. 2 case, docs/benchmark.md);
- mechanical energy sum |tau . nu| dt (tau the control wrench, nu the body velocity; the
  wrench is held over a step) and total variation sum_k sum_i |tau_{k+1,i} - tau_{k,i}|
  (N and N m summed as numbers: chatter);
- with the task's `wrench_limit` ({axis: [min, max]} of surge X N, sway Y N, yaw N N m: what
  the ship's actuators can give, ship_sweep.tuning.attainable_wrench): `beyond_reach`, the
  fraction of the steps whose wrench is outside it on any of the three axes, and
  `beyond_reach_peak`, the largest |tau_i| / limit_i (> 1: beyond reach at least once);
- failure: diverged (the plant stopped the run: state_limits, a non-finite state, or the run
  ended before its duration) or off the corridor (|e| > corridor), the earlier of the two.
"""

from __future__ import annotations

import math

import numpy as np

LATE_FRACTION = 0.75  # "late": t >= t0 + 0.75 (t_end - t0), as analysis.metrics
AXES = {"surge": 0, "sway": 1, "yaw": 5}  # the wrench_limit's axes: tau's rows X, Y, N


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.arctan2(np.sin(a), np.cos(a))


def errors(t: np.ndarray, states: np.ndarray, task: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(cross-track, heading, speed) errors per step for a path or a set-point task."""
    from ship_plant.kinematics import quaternion_to_euler, quaternion_to_rotation

    if task.get("path"):
        from .analysis import RunData, Series, path_track

        path = task["path"]
        track = path_track(RunData(name="", odom=Series(t, states), path=path))
        return track.cross_track, track.heading_error, track.along_path_speed - float(path["speed"])
    x_set, y_set, psi_set = (float(v) for v in task["setpoint"])
    psi = quaternion_to_euler(states[:, 3:7])[:, 2]
    p_dot = np.einsum("nij,nj->ni", quaternion_to_rotation(states[:, 3:7]), states[:, 7:10])
    distance = np.hypot(states[:, 0] - x_set, states[:, 1] - y_set)
    return distance, _wrap(psi - psi_set), np.hypot(p_dot[:, 0], p_dot[:, 1])


def score(
    t: np.ndarray,
    states: np.ndarray,
    tau: np.ndarray,
    task: dict,
    corridor: float = 5.0,
    diverged_at_s: float | None = None,
    duration_s: float | None = None,
) -> dict[str, float | bool | str]:
    """The row's metrics (see the module's docstring); NaN where a run has no steps to measure."""
    from ship_plant.kinematics import quaternion_to_euler

    t = np.asarray(t, dtype=float)
    states = np.asarray(states, dtype=float)
    tau = np.asarray(tau, dtype=float)
    if len(t) < 2:
        return {"failed": True, "failed_at_s": float(t[0]) if len(t) else 0.0, "failure": "no steps"}
    cross, heading, speed = errors(t, states, task)
    angles = quaternion_to_euler(states[:, 3:7])
    roll = angles[:, 0]
    dt = np.diff(t)
    hold = np.append(dt, 0.0)  # each step's value held until the next step (the last: not at all)
    late = t >= t[0] + LATE_FRACTION * (t[-1] - t[0])
    a = np.abs(cross)
    out: dict[str, float | bool | str] = {
        "cross_track_rms": float(np.sqrt(np.mean(cross**2))),
        "cross_track_max": float(a.max()),
        "cross_track_iae": float(np.sum(a * hold)),
        "cross_track_late_rms": float(np.sqrt(np.mean(cross[late] ** 2))),
        "cross_track_late_max": float(a[late].max()),
        "cross_track_late_iae": float(np.sum((a * hold)[late])),
        "heading_rms": float(np.sqrt(np.mean(heading**2))),
        "heading_late_rms": float(np.sqrt(np.mean(heading[late] ** 2))),
        "roll_rms": float(np.sqrt(np.mean(roll**2))),
        "roll_max": float(np.abs(roll).max()),
        "heave_max": float(np.abs(states[:, 2]).max()),
        "pitch_max": float(np.abs(angles[:, 1]).max()),
        "speed_rms": float(np.sqrt(np.mean(speed**2))),
        "energy": float(np.sum(np.abs(np.einsum("ni,ni->n", tau, states[:, 7:13])) * hold)),
        "total_variation": float(np.sum(np.abs(np.diff(tau, axis=0)))),
        "duration_s": float(t[-1] - t[0]),
    }
    if task.get("wrench_limit"):
        out |= beyond_reach(tau, task["wrench_limit"])
    failed_at, failure = math.inf, ""
    if diverged_at_s is not None and math.isfinite(diverged_at_s):
        failed_at, failure = float(diverged_at_s), "diverged"
    elif duration_s is not None and t[-1] - t[0] < duration_s - 1e-9:
        failed_at, failure = float(t[-1]), "diverged"
    off = np.nonzero(~(a <= corridor))[0]  # NaN counts as off
    if off.size and t[off[0]] < failed_at:
        failed_at, failure = float(t[off[0]]), f"off the {corridor:g} m corridor"
    out |= {
        "failed": bool(failure),
        "failed_at_s": failed_at if failure else float("nan"),
        "failure": failure,
    }
    return out


def beyond_reach(tau: np.ndarray, limit: dict) -> dict[str, float]:
    """The fraction of steps whose wrench is outside limit ({axis: [min, max]}) on any axis of
    AXES, and the peak of |tau_i| / bound_i (the bound of tau_i's sign: surge's astern is smaller)."""
    tau = np.asarray(tau, dtype=float)
    outside = np.zeros(len(tau), dtype=bool)
    peak = 0.0
    for axis, (low, high) in limit.items():
        x = tau[:, AXES[axis]]
        outside |= ~((x >= low) & (x <= high))  # NaN counts as beyond
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(x >= 0, x / high, x / low)
        peak = max(peak, float(np.nanmax(ratio)) if len(x) else 0.0)
    return {"beyond_reach": float(outside.mean()) if len(tau) else 0.0, "beyond_reach_peak": peak}


def track(t: np.ndarray, states: np.ndarray, task: dict, every: int = 10) -> dict[str, list[float]]:
    """For the figures, at every `every`-th step and the last: the time, the horizontal track (x, y),
    the cross-track error and the heading (yaw) error (errors()[0], [1])."""
    index = np.unique(np.append(np.arange(0, len(states), every), len(states) - 1))
    t, states = np.asarray(t)[index], np.asarray(states)[index]
    cross, heading, _ = errors(t, states, task)
    return {
        "track.t": t.tolist(),
        "track.x": states[:, 0].tolist(),
        "track.y": states[:, 1].tolist(),
        "track.cross_track": cross.tolist(),
        "track.heading_error": heading.tolist(),
    }


def bag_arrays(odom_t: np.ndarray, wrench_t: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """The control wrench at each odometry step from a bag's series (a step without one: the last held,
    as the plant holds it; zero before the first)."""
    tau = np.zeros((len(odom_t), 6))
    index = np.searchsorted(odom_t, wrench_t)
    ok = (index < len(odom_t)) & (odom_t[np.minimum(index, len(odom_t) - 1)] == wrench_t)
    have = np.zeros(len(odom_t), dtype=bool)
    tau[index[ok]] = wrench[ok]
    have[index[ok]] = True
    last = np.maximum.accumulate(np.where(have, np.arange(len(odom_t)), -1))
    return np.where((last >= 0)[:, None], tau[np.maximum(last, 0)], 0.0)
