"""The benchmark's automatic tune (`tune:` of a benchmark file): a small grid on training seeds.

Fairness, written down (issue 22): every baseline's gains come from one rule, the closed-loop
bandwidth omega_n and damping zeta of the Udwadia-Kalaba Baumgarte pairs of the task
(h'' + beta h' + alpha h = 0: omega_n = sqrt(alpha), zeta = beta / (2 omega_n)), turned into
the law's own gains by its `from_vessel` rule.  The tune asks whether another bandwidth or
damping would have served the law better, on disturbance seeds that are never scored.

The search space: two factors on the law's tracking pairs, omega_n -> b omega_n and zeta -> d
zeta, so alpha -> b^2 alpha and beta -> b d beta (exact at b = d = 1: the rule itself).  The
pairs are the path group's cross-track (path.alpha, path.beta) and heading (path.heading_alpha,
path.heading_beta) pairs of a path law, and the position pair of dp_pid (baseline.dp.alpha,
baseline.dp.beta).  Each law keeps its own rule from pair to gains (LOS lookahead, PID, ISMC
surface, backstepping K1 K2 Gamma), so the tune moves along the family the rule defines rather
than over a dozen unrelated gains: two numbers per law, a grid small enough to batch, and the
same two numbers for every law.  The roll PD and the surge PI stay at the rule: the objective
does not see them, and roll is the paper's constraint, which a cross-track objective would trade
away.

The grid is every (b, d) of `bandwidth` x `damping`, with the rule's (1, 1) always in it, so the
tuned point is never worse than the rule on the training seeds.  Its objective is the mean over
the training runs (the tune's conditions x training seeds) of one score column (default the late
cross-track RMS, m), a failed run counting `failure_penalty` instead, and so does an infeasible
one: a run whose ideal wrench is beyond the actuators' reach (attainable_wrench: what the
catamaran's actuator set gives at all on surge, sway and yaw) for more than `max_beyond_reach` of
its steps (default 0: at any step).  Without it there is no optimum to find: with an ideal wrench
more bandwidth always tracks better, and the grid's edge chose.  A grid, not an optimizer:
every point of one controller x task is a ship of one batch (the engine stacks the law's ships,
each its own gains), it is deterministic, and its points are reported.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

TUNABLE = ("los_pid", "los_ismc", "backstepping", "dp_pid")
KEYS = {
    "controllers",
    "bandwidth",
    "damping",
    "seeds",
    "conditions",
    "duration",
    "objective",
    "failure_penalty",
    "max_beyond_reach",
}
DEFAULTS = {
    "bandwidth": (0.5, 1.0, 2.0),
    "damping": (0.7, 1.0, 1.4),
    "seeds": (1001, 1002),
    "objective": "cross_track_late_rms",
    "failure_penalty": 1000.0,
    "max_beyond_reach": 0.0,
}
OBJECTIVES = (  # score columns the tune may minimise: errors of the task (m, m s, rad, m/s)
    "cross_track_rms",
    "cross_track_max",
    "cross_track_iae",
    "cross_track_late_rms",
    "cross_track_late_max",
    "cross_track_late_iae",
    "heading_rms",
    "speed_rms",
)
MAX_POINTS = 100  # a small search: more is a sweep (ship-sim sweep)


class TuneError(ValueError):
    """A `tune:` field that cannot run: one line, naming the field."""


@dataclass(frozen=True)
class Tune:
    controllers: tuple[str, ...]  # the baselines tuned: each gets a "NAME (tuned)" row
    bandwidth: tuple[float, ...]  # factors b on omega_n, 1 included
    damping: tuple[float, ...]  # factors d on zeta, 1 included
    seeds: tuple[int, ...]  # training disturbance seeds, disjoint from the scored ones
    conditions: tuple[str, ...]  # ideal-wrench conditions with a disturbance
    duration: float  # s of a training run
    objective: str  # a score column, minimised
    failure_penalty: float  # the objective's value for a failed training run
    max_beyond_reach: float = DEFAULTS["max_beyond_reach"]  # a training run whose ideal wrench is
    # beyond the actuators' reach (attainable_wrench) for more than this fraction of its steps is
    # infeasible: it counts failure_penalty (0: at any step; 1: no limit)

    def points(self) -> list[tuple[float, float]]:
        """(b, d) of the grid, the rule's (1, 1) first: a tie keeps the rule."""
        grid = [(b, d) for b in self.bandwidth for d in self.damping]
        return [(1.0, 1.0)] + [p for p in grid if p != (1.0, 1.0)]


def at_edge(tune: Tune, point: tuple[float, float]) -> list[str]:
    """The factors of the point at the top or bottom of their grid (a grid of one value has no edge):
    the objective may fall further beyond it, so the grid, not the objective, chose there."""
    out = []
    for name, value, grid in (("bandwidth", point[0], tune.bandwidth), ("damping", point[1], tune.damping)):
        if len(grid) > 1 and value in (min(grid), max(grid)):
            out.append(f"{name} {value:g} is the grid's {'largest' if value == max(grid) else 'smallest'}")
    return out


def at_reach(tune: Tune, point: tuple[float, float], infeasible: dict[tuple[float, float], int]) -> str:
    """Whether the actuators' reach, not the objective, stopped the bandwidth: the next larger
    bandwidth of the grid at the point's damping had an infeasible training run ("" if not)."""
    larger = sorted(b for b in tune.bandwidth if b > point[0])
    if larger and infeasible.get((larger[0], point[1]), 0):
        n = infeasible[(larger[0], point[1])]
        return f"bandwidth {larger[0]:g} is beyond the actuators' reach ({n} infeasible training runs)"
    return ""


def _factors(at: str, value) -> tuple[float, ...]:
    if not isinstance(value, list) or not value:
        raise TuneError(f"{at}: a non-empty list of positive factors, got {value!r}")
    for i, f in enumerate(value):
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not (math.isfinite(f) and f > 0):
            raise TuneError(f"{at}[{i}]: must be a positive number, got {f!r}")
    return tuple(dict.fromkeys([1.0] + [float(f) for f in value]))  # the rule's factor always in


def parse_tune(
    data,
    where: str,
    controllers: list[str],
    conditions: dict[str, dict],
    actuated: frozenset,
    scored_seeds: range,
    duration: float,
) -> Tune | None:
    """The `tune:` section of a benchmark file (None: no tune), checked field by field."""
    if data is None:
        return None
    at = f"{where}: tune"
    if not isinstance(data, dict):
        raise TuneError(f"{at}: must be a mapping of {', '.join(sorted(KEYS))}")
    unknown = sorted(map(str, set(data) - KEYS))
    if unknown:
        raise TuneError(f"{at}: unknown field(s) {', '.join(unknown)}")
    tuned = data.get("controllers", [c for c in controllers if c in TUNABLE])
    if not isinstance(tuned, list) or not tuned:
        raise TuneError(f"{at}.controllers: a non-empty list of {', '.join(TUNABLE)}")
    for i, name in enumerate(tuned):
        if name not in TUNABLE or name not in controllers:
            raise TuneError(
                f"{at}.controllers[{i}]: '{name}' is not a baseline of controllers ({', '.join(TUNABLE)})"
            )
    if len(set(tuned)) != len(tuned):
        raise TuneError(f"{at}.controllers: a controller is named twice")
    seeds = data.get("seeds", list(DEFAULTS["seeds"]))
    if not isinstance(seeds, list) or not seeds:
        raise TuneError(f"{at}.seeds: a non-empty list of training seeds (integers >= 0)")
    for i, s in enumerate(seeds):
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise TuneError(f"{at}.seeds[{i}]: must be an integer >= 0, got {s!r}")
    if len(set(seeds)) != len(seeds):
        raise TuneError(f"{at}.seeds: a seed is named twice")
    overlap = sorted(set(seeds) & set(scored_seeds))
    if overlap:
        raise TuneError(
            f"{at}.seeds: {', '.join(map(str, overlap))} also scored (seed {scored_seeds.start}, "
            f"seeds {len(scored_seeds)}): training seeds are never scored"
        )
    default_conditions = [k for k, c in conditions.items() if "disturbance" in c and k not in actuated]
    tune_conditions = data.get("conditions", default_conditions)
    if not isinstance(tune_conditions, list) or not tune_conditions:
        raise TuneError(
            f"{at}.conditions: a non-empty list of ideal-wrench conditions with a disturbance (to seed)"
        )
    for i, name in enumerate(tune_conditions):
        if name not in conditions:
            raise TuneError(f"{at}.conditions[{i}]: '{name}' is none of conditions")
        if "disturbance" not in conditions[name]:
            raise TuneError(
                f"{at}.conditions[{i}]: '{name}' has no disturbance: its one run is the scored one"
            )
        if name in actuated:
            raise TuneError(
                f"{at}.conditions[{i}]: '{name}' is actuated (over DDS): the tune runs in-process"
            )
    if len(set(tune_conditions)) != len(tune_conditions):
        raise TuneError(f"{at}.conditions: a condition is named twice")
    tune_duration = data.get("duration", duration)
    if isinstance(tune_duration, bool) or not isinstance(tune_duration, (int, float)):
        raise TuneError(f"{at}.duration: must be a number, got {tune_duration!r}")
    if not (math.isfinite(tune_duration) and tune_duration >= 0.01):
        raise TuneError(f"{at}.duration: must be >= 0.01, got {tune_duration!r}")
    objective = data.get("objective", DEFAULTS["objective"])
    if objective not in OBJECTIVES:
        raise TuneError(f"{at}.objective: '{objective}' is none of {', '.join(OBJECTIVES)}")
    penalty = data.get("failure_penalty", DEFAULTS["failure_penalty"])
    if (
        isinstance(penalty, bool)
        or not isinstance(penalty, (int, float))
        or not (math.isfinite(penalty) and penalty > 0)
    ):
        raise TuneError(f"{at}.failure_penalty: must be a positive number, got {penalty!r}")
    reach = data.get("max_beyond_reach", DEFAULTS["max_beyond_reach"])
    if isinstance(reach, bool) or not isinstance(reach, (int, float)) or not (0 <= reach <= 1):
        raise TuneError(f"{at}.max_beyond_reach: a fraction of the run in [0, 1], got {reach!r}")
    bandwidth = _factors(f"{at}.bandwidth", data.get("bandwidth", list(DEFAULTS["bandwidth"])))
    damping = _factors(f"{at}.damping", data.get("damping", list(DEFAULTS["damping"])))
    if len(bandwidth) * len(damping) > MAX_POINTS:
        raise TuneError(
            f"{at}: bandwidth x damping is {len(bandwidth) * len(damping)} points, at most {MAX_POINTS}"
        )
    return Tune(
        tuple(tuned),
        bandwidth,
        damping,
        tuple(seeds),
        tuple(tune_conditions),
        float(tune_duration),
        objective,
        float(penalty),
        float(reach),
    )


def scaled_pair(alpha: float, beta: float, bandwidth: float, damping: float) -> tuple[float, float]:
    """(alpha, beta) at omega_n -> bandwidth omega_n, zeta -> damping zeta: (b^2 alpha, b d beta)."""
    return bandwidth * bandwidth * alpha, bandwidth * damping * beta


def pair_names(controller: str) -> tuple[tuple[str, str], ...]:
    """The parameters of the law's tracking pairs, as the baseline node reads them."""
    if controller == "dp_pid":
        return (("baseline.dp.alpha", "baseline.dp.beta"),)
    return (("path.alpha", "path.beta"), ("path.heading_alpha", "path.heading_beta"))


def pairs_at(controller: str, section: dict, bandwidth: float, damping: float) -> dict[str, float]:
    """The controller node's parameters of the point (b, d), from its rule section (the `baseline`
    group and the path group of benchmark.controller_section): {} at the rule (1, 1), so that
    the rule's runs are the rule's own, bit for bit."""
    if (bandwidth, damping) == (1.0, 1.0):
        return {}
    out = {}
    for a_name, b_name in pair_names(controller):
        a, b = lookup(section, a_name), lookup(section, b_name)
        out[a_name], out[b_name] = scaled_pair(a, b, bandwidth, damping)
    return out


def lookup(section: dict, dotted: str) -> float:
    """section["a"]["b"] of "a.b"; a path parameter the group leaves out: PathSpec's default."""
    from ship_controller.path import PathSpec

    *groups, key = dotted.split(".")
    node = section
    for g in groups:
        node = node.get(g, {})
    if key in node:
        return float(node[key])
    return float(getattr(PathSpec(""), key))


def attainable_wrench(speed: float, actuator_file: str = "", vessel_file: str = "") -> dict[str, list[float]]:
    """What the actuator set can give at all on each horizontal axis, at surge speed `speed` (m/s
    through the water, the task's path speed; 0 holding a set point): {"surge": [X_min, X_max] N,
    "sway": [Y_min, Y_max] N, "yaw": [N_min, N_max] N m}.

    From the allocation's own model (ActuatorSet.force_matrix at nu = (speed, 0, ..., 0), the
    vessel's rho_water): tau = B f with f in [f_min, f_max], so the extremes of tau_i are
    sum_j B_ij f_max_j for B_ij > 0 plus B_ij f_min_j for B_ij < 0 (and the reverse), every other
    axis free.  That is the widest the axis can reach whatever the others do: a demand beyond it
    cannot be met by any allocation (a necessary condition, so no demand the ship could meet is
    counted against a gain).  The rudders' lift is force_matrix's, with the slipstream of full
    thrust (the most a rudder gives).  The catamaran at 1 m/s: surge -24 .. 40 kN (2 x 20 kN
    ahead, 2 x 12 kN astern), sway +-28.0 kN, yaw +-305 kN m (docs/benchmark.md)."""
    from ship_plant.actuators import load_actuator_set
    from ship_plant.vessel import load_vessel

    actuators = load_actuator_set(actuator_file or None)
    rho = float(load_vessel(vessel_file or None)["rho_water"])
    B, low, high = actuators.force_matrix(np.array([float(speed), 0.0, 0.0, 0.0, 0.0, 0.0]), rho)
    out = {}
    for axis, row in (("surge", 0), ("sway", 1), ("yaw", 5)):
        b = B[row]
        out[axis] = [
            float(np.sum(np.where(b > 0, b * low, b * high))) + 0.0,
            float(np.sum(np.where(b > 0, b * high, b * low))) + 0.0,
        ]
    return out


def infeasible(row: dict, max_beyond_reach: float) -> bool:
    """A run whose ideal wrench was beyond the actuators' reach (score.beyond_reach, the fraction of
    its steps) for more than max_beyond_reach of the run: gains this ship cannot carry out."""
    v = row.get("score.beyond_reach")
    return max_beyond_reach < 1.0 and v is not None and not (v <= max_beyond_reach)


def failed(row: dict, key: str, max_beyond_reach: float = 1.0) -> bool:
    """A training run the objective cannot count: an error, a failed run, no finite score.KEY, or
    (max_beyond_reach < 1) a run beyond the actuators' reach (infeasible)."""
    v = row.get(f"score.{key}")
    return (
        row.get("status") == "error"
        or bool(row.get("score.failed"))
        or v is None
        or not math.isfinite(v)
        or infeasible(row, max_beyond_reach)
    )


def objective(rows: list[dict], key: str, penalty: float, max_beyond_reach: float = 1.0) -> float:
    """Mean over the rows of score.KEY, a failed or infeasible run (failed) counting penalty."""
    values = [penalty if failed(r, key, max_beyond_reach) else float(r[f"score.{key}"]) for r in rows]
    return float(np.mean(values)) if values else float("nan")


def best(values: dict[tuple[float, float], float]) -> tuple[float, float]:
    """The point with the lowest objective; a tie (or NaN) keeps the earlier one: the rule, first."""
    points = list(values)
    chosen = points[0]
    for point in points[1:]:
        v, low = values[point], values[chosen]
        if math.isfinite(v) and (not math.isfinite(low) or v < low):
            chosen = point
    return chosen


def law_gains(controller: str, section: dict, vessel_file: str = "") -> dict:
    """The law's own gains of a controller section (its from_vessel rule on the nominal model), as
    numbers and lists: what the tuned point means in the law's terms (tuned_gains.yaml)."""
    from ship_controller.baseline_laws import build_law
    from ship_controller.path import PathSpec
    from ship_plant.vessel import load_vessel

    baseline = section["baseline"]
    path = None
    if "path" in section:
        fields = {f.name for f in dataclasses.fields(PathSpec)}
        path = PathSpec(**{k: v for k, v in section["path"].items() if k in fields})
    dp = baseline.get("dp", {})
    law = build_law(
        controller,
        load_vessel(vessel_file),
        path,
        roll_alpha=baseline["roll_alpha"],
        roll_beta=baseline["roll_beta"],
        **({"setpoint": dp["setpoint"], "dp_alpha": dp["alpha"], "dp_beta": dp["beta"]} if dp else {}),
    )
    return _plain(dataclasses.asdict(law.gains))


def _plain(value):
    """Numbers, lists and dicts for YAML (numpy arrays and scalars as lists and floats)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if np.ndim(value):
        return np.asarray(value, dtype=float).tolist()
    if isinstance(value, (int, float, np.number)) and not isinstance(value, bool):
        return float(value)
    return value
