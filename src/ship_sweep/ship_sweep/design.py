"""Sweep files: a base scenario, distributions over its node parameters, the samples drawn from them.

A sweep file (YAML)::

    base: paper_uncertain_compensated   # a shipped scenario's name, or a file (relative to this one)
    samples: 1000                       # draws of the random parameters (each run at every grid point)
    seed: 14                            # the design and every sample's seed follow from it
    duration: 60.0                      # optional: plant.duration of every sample, s
    sampling: lhs                       # lhs (Latin hypercube, scipy.stats.qmc; default) or random
    pass:                               # optional: the pass criterion of summary.json
      metric: path_error.late_max_abs   # a column of the results (a metric of `ship-sim analyze`)
      max: 1.0e-3
    parameters:                         # NODE.PARAMETER (ROS's dotted name) -> distribution
      plant.mass_uncertainty: {uniform: [0.0, 0.5]}
      controller.compensation.k: {normal: {mean: 10.0, std: 2.0, low: 1.0, high: 20.0}}
      disturbance.waves.mode: {choice: [none, jonswap]}
      disturbance.wind.gust_std: {choice: {values: [0.0, 1.0], weights: [0.5, 0.5]}}
      disturbance.waves.components: {integers: [50, 200]}       # both ends included
      controller.compensation.enabled: {grid: [true, false]}

uniform and normal are the continuous ones: Latin-hypercube strata by default (one
dimension each; normal by the inverse CDF of the normal truncated to [low, high], bounds
required).  choice and integers are drawn independently from the sweep's generator.  grid
parameters are not drawn: every draw runs at every point of their Cartesian product, so
the rows are samples x grid points.  Each sample gets a seed (from the sweep's seed and
its index); unless disturbance.seed is swept, it is the sample's disturbance.seed (its sea
and gusts).

Everything is checked before anything runs (SweepError naming the fault): the file's keys,
each distribution, each parameter (the node must be in the base scenario and declare it),
each sampled value against the node's declared type, range and choices, and the base
scenario built by the nodes' own code (validate.validate) at the extremes of every
parameter (all low, all high, every discrete value).
"""

from __future__ import annotations

import hashlib
import importlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from ship_bringup.processes import node_module
from ship_bringup.scenario import Scenario, ScenarioError, load_scenario

# what a sample runs (the recorder: nothing)
SIMULATED_NODES = ("plant", "controller", "disturbance", "sensors", "estimator")
# The estimator models the sensors by the sensor node's values (docs/sensors.md: "give it the
# sensor node's"): a sample that sets one of these on the sensors sets the estimator's too,
# unless it sets the estimator's itself (a deliberately mismatched filter).
ESTIMATOR_FOLLOWS_SENSORS = ("gnss.preset", "imu.preset", "imu.rate", "compass.sigma")
KINDS = ("uniform", "normal", "choice", "integers", "grid")
SAMPLINGS = ("lhs", "random")
TOP_KEYS = {"base", "samples", "seed", "duration", "sampling", "pass", "parameters", "description"}
MAX_SAMPLES = 10_000_000
# Rows (samples x grid points) a sweep may have unless --max-rows says more: its design is built
# in memory and written to design.json before any sample runs (about 0.4 kB and 1 kB a row), so
# a mistyped size (samples: 10000000, or a grid of a million points) would take gigabytes.
MAX_ROWS = 100_000
# A normal whose [low, high] holds less of its mass than this puts every sample at a bound
# (its CDF is flat there in floating point): such a distribution is refused.
MIN_NORMAL_MASS = 1e-9


class SweepError(ValueError):
    """A sweep file that cannot run, naming the file and the key, parameter or value at fault."""


@dataclass(frozen=True)
class Distribution:
    parameter: str  # node.name
    kind: str  # one of KINDS
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    values: tuple = ()
    weights: tuple | None = None

    @property
    def node(self) -> str:
        return self.parameter.split(".", 1)[0]

    @property
    def name(self) -> str:
        return self.parameter.split(".", 1)[1]

    @property
    def continuous(self) -> bool:
        return self.kind in ("uniform", "normal")

    def extremes(self) -> list:
        """The values the base scenario is validated with: the bounds, or every discrete value."""
        if self.kind in ("uniform", "normal"):
            return [self.low, self.high]
        if self.kind == "integers":
            return [int(self.low), int(self.high)]
        return list(dict.fromkeys(self.values))


@dataclass
class Sweep:
    path: Path
    text: str  # the file as read: DIR/sweep.yaml is this, a resumed sweep is checked against it
    base: Scenario
    samples: int
    seed: int
    sampling: str
    duration: float | None
    parameters: list[Distribution]
    pass_metric: str | None = None
    pass_max: float | None = None
    declared: dict[str, dict] = field(default_factory=dict)  # parameter -> its declaration (declarations)

    @property
    def grid(self) -> list[Distribution]:
        return [d for d in self.parameters if d.kind == "grid"]

    @property
    def digest(self) -> str:
        return hashlib.sha256(self.text.encode()).hexdigest()[:16]


def _number(where: str, value, integer: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SweepError(f"{where}: {value!r} is not a number")
    if not math.isfinite(value):
        raise SweepError(f"{where}: {value!r} is not finite")
    if integer and value != int(value):
        raise SweepError(f"{where}: {value!r} is not an integer")
    return int(value) if integer else float(value)


def parse_distribution(where: str, parameter: str, spec) -> Distribution:
    """{kind: arguments} -> Distribution; SweepError naming the parameter and the fault."""
    here = f"{where}: parameter '{parameter}'"
    if not isinstance(spec, dict) or len(spec) != 1:
        raise SweepError(
            f"{here}: needs one distribution, {{KIND: ARGUMENTS}} with KIND one of {', '.join(KINDS)}"
        )
    ((kind, args),) = spec.items()
    if kind not in KINDS:
        raise SweepError(f"{here}: unknown distribution '{kind}' (expected one of {', '.join(KINDS)})")
    here = f"{here}: {kind}"
    if kind in ("uniform", "integers"):
        if isinstance(args, dict):
            unknown = set(args) - {"low", "high"}
            if unknown or set(args) != {"low", "high"}:
                raise SweepError(f"{here}: needs low and high (got {sorted(args)})")
            args = [args["low"], args["high"]]
        if not isinstance(args, list) or len(args) != 2:
            raise SweepError(f"{here}: needs [low, high], got {args!r}")
        low = _number(f"{here} low", args[0], kind == "integers")
        high = _number(f"{here} high", args[1], kind == "integers")
        if not low < high if kind == "uniform" else not low <= high:
            raise SweepError(f"{here}: low {low} must be below high {high}")
        return Distribution(parameter, kind, low=low, high=high)
    if kind == "normal":
        if not isinstance(args, dict) or set(args) != {"mean", "std", "low", "high"}:
            got = sorted(args) if isinstance(args, dict) else repr(args)
            raise SweepError(f"{here}: needs {{mean, std, low, high}} (bounds are required), got {got}")
        mean, std = _number(f"{here} mean", args["mean"]), _number(f"{here} std", args["std"])
        low, high = _number(f"{here} low", args["low"]), _number(f"{here} high", args["high"])
        if not std > 0:
            raise SweepError(f"{here}: std {std} must be positive")
        if not low < high:
            raise SweepError(f"{here}: low {low} must be below high {high}")
        from scipy.stats import norm

        # the mass design() draws from (the same CDF): none means every sample clipped to a bound
        mass = float(norm.cdf((high - mean) / std) - norm.cdf((low - mean) / std))
        if not mass > MIN_NORMAL_MASS:
            raise SweepError(
                f"{here}: [low, high] = [{low}, {high}] holds {mass:.3g} of the normal's mass (mean {mean}, "
                f"std {std}): every sample would sit at a bound; put the mean nearer or widen the bounds"
            )
        return Distribution(parameter, kind, low=low, high=high, mean=mean, std=std)
    weights = None
    if kind == "choice" and isinstance(args, dict):
        if "values" not in args or set(args) - {"values", "weights"}:
            raise SweepError(f"{here}: needs values (and optionally weights), got {sorted(args)}")
        weights, args = args.get("weights"), args["values"]
    if not isinstance(args, list) or not args:
        raise SweepError(f"{here}: needs a non-empty list of values, got {args!r}")
    for value in args:
        if not isinstance(value, (bool, int, float, str)) or (
            isinstance(value, float) and not math.isfinite(value)
        ):
            raise SweepError(f"{here}: value {value!r} is not a finite number, a boolean or a string")
    if len({type(v) for v in args} - {int, float}) + bool({type(v) for v in args} & {int, float}) > 1:
        raise SweepError(f"{here}: values {args!r} mix types")
    if weights is not None:
        if not isinstance(weights, list) or len(weights) != len(args):
            raise SweepError(f"{here}: weights must be a list as long as values")
        weights = [_number(f"{here} weight", w) for w in weights]
        if any(w < 0 for w in weights) or not sum(weights) > 0:
            raise SweepError(f"{here}: weights must be >= 0 and not all zero")
        weights = tuple(w / sum(weights) for w in weights)
    return Distribution(parameter, kind, values=tuple(args), weights=weights)


def load_sweep(
    path: Path | str, samples: int | None = None, check: bool = True, max_rows: int | None = MAX_ROWS
) -> Sweep:
    """Read, check and (check=True) validate a sweep file against its base scenario's nodes.

    max_rows: refuse more rows (samples x grid points) than this; None: no limit (a resumed
    sweep, whose design exists already)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        data = yaml.safe_load(text)
    except OSError as exc:
        raise SweepError(f"sweep {path}: cannot read it: {exc.strerror}") from exc
    except (UnicodeDecodeError, yaml.YAMLError) as exc:
        raise SweepError(f"sweep {path}: not valid YAML: {' '.join(str(exc).split())}") from exc
    return parse_sweep(path, text, data, samples, check, max_rows)


def parse_sweep(
    path: Path,
    text: str,
    data,
    samples: int | None = None,
    check: bool = True,
    max_rows: int | None = MAX_ROWS,
) -> Sweep:
    where = f"sweep {path}"
    if not isinstance(data, dict):
        raise SweepError(f"{where}: must be a mapping with base, samples, seed and parameters")
    unknown = sorted(set(map(str, data)) - TOP_KEYS)
    if unknown:
        raise SweepError(
            f"{where}: unknown key(s) {', '.join(unknown)} (expected {', '.join(sorted(TOP_KEYS))})"
        )
    for key in ("base", "parameters"):
        if key not in data:
            raise SweepError(f"{where}: needs '{key}'")
    base_name = data["base"]
    if not isinstance(base_name, str) or not base_name:
        raise SweepError(f"{where}: base: a shipped scenario's name or a file, got {base_name!r}")
    candidate = (path.parent / base_name) if not Path(base_name).is_absolute() else Path(base_name)
    try:
        base = load_scenario(str(candidate) if candidate.exists() else base_name)
    except ScenarioError as exc:
        raise SweepError(f"{where}: base: {exc}") from exc
    count = samples if samples is not None else data.get("samples", 1)
    count = _number(f"{where}: samples", count, integer=True)
    if not 1 <= count <= MAX_SAMPLES:
        raise SweepError(f"{where}: samples: {count} is not in 1-{MAX_SAMPLES}")
    seed = _number(f"{where}: seed", data.get("seed", 0), integer=True)
    if not 0 <= seed < 2**63:
        raise SweepError(f"{where}: seed: {seed} is not in 0-{2**63 - 1}")
    sampling = data.get("sampling", "lhs")
    if sampling not in SAMPLINGS:
        raise SweepError(f"{where}: sampling: '{sampling}' is not one of {', '.join(SAMPLINGS)}")
    duration = data.get("duration")
    if duration is not None:
        duration = _number(f"{where}: duration", duration)
        if not 0 < duration <= 1e7:
            raise SweepError(f"{where}: duration: {duration} s must be in (0, 1e7]")
    pass_metric = pass_max = None
    if data.get("pass") is not None:
        criterion = data["pass"]
        if not isinstance(criterion, dict) or set(criterion) != {"metric", "max"}:
            raise SweepError(f"{where}: pass: needs {{metric: COLUMN, max: VALUE}}, got {criterion!r}")
        pass_metric = str(criterion["metric"])
        pass_max = _number(f"{where}: pass: max", criterion["max"])
    parameters = data["parameters"]
    if not isinstance(parameters, dict) or not parameters:
        raise SweepError(f"{where}: parameters: needs a mapping of NODE.PARAMETER to a distribution")
    distributions = []
    for parameter, spec in parameters.items():
        parameter = str(parameter)
        node = parameter.split(".", 1)[0]
        if "." not in parameter or node not in SIMULATED_NODES:
            raise SweepError(
                f"{where}: parameter '{parameter}': name it NODE.PARAMETER with NODE one of "
                f"{', '.join(SIMULATED_NODES)}"
            )
        if node not in base.parameters:
            raise SweepError(f"{where}: parameter '{parameter}': the base scenario {base.path} has no {node}")
        distributions.append(parse_distribution(where, parameter, spec))
    points = math.prod(len(d.values) for d in distributions if d.kind == "grid")
    rows = count * points
    if max_rows is not None and rows > max_rows:  # refused before design() allocates them
        size = f"{count} samples x {points} grid points = {rows} rows" if points > 1 else f"{rows} rows"
        raise SweepError(
            f"{where}: {size} is beyond the limit of {max_rows} rows a sweep may have (its design is held "
            f"in memory and in design.json): --max-rows {rows} allows it"
        )
    sweep = Sweep(path, text, base, count, seed, sampling, duration, distributions, pass_metric, pass_max)
    if check:
        sweep.declared = declarations(sweep)
        validate_extremes(sweep)
    return sweep


# ---- the nodes' declarations ------------------------------------------------------------


def declarations(sweep: Sweep) -> dict[str, dict]:
    """parameter -> {type, low, high, choices} as the node declares it, built from the base scenario.

    SweepError for a parameter the node does not declare, or a list parameter.
    """
    import rclpy
    from rcl_interfaces.msg import ParameterType

    from ship_bringup.validate import CLASSES_BY_MODULE, NODE_CLASSES

    names = {"bool": ParameterType.PARAMETER_BOOL, "integer": ParameterType.PARAMETER_INTEGER}
    names |= {"double": ParameterType.PARAMETER_DOUBLE, "string": ParameterType.PARAMETER_STRING}
    kinds = {v: k for k, v in names.items()}
    out: dict[str, dict] = {}
    for node_name in sorted({d.node for d in sweep.parameters}):
        context = rclpy.Context()
        args = [
            "--ros-args",
            "--log-level",
            "fatal",
            "-r",
            "__ns:=/ship",
            "--params-file",
            str(sweep.base.path),
        ]
        with _DiscoveryOff():
            rclpy.init(args=args, context=context, domain_id=0)
        node = None
        try:
            # the module the runner starts for this section (a `baseline` group: BaselineControllerNode's)
            name = node_module(node_name, sweep.base.parameters.get(node_name))
            module = importlib.import_module(name)
            node = getattr(module, CLASSES_BY_MODULE.get(name, NODE_CLASSES[node_name]))(
                context=context, start_parameter_services=False
            )
            for d in (d for d in sweep.parameters if d.node == node_name):
                if not node.has_parameter(d.name):
                    declared = sorted(n for n in node._parameters if not n.startswith("use_sim_time"))
                    close = [n for n in declared if n.split(".")[-1] == d.name.split(".")[-1]]
                    hint = f" (did you mean {', '.join(close)}?)" if close else ""
                    raise SweepError(
                        f"sweep {sweep.path}: parameter '{d.parameter}': node '{node_name}' declares no "
                        f"parameter '{d.name}'{hint}"
                    )
                descriptor = node.describe_parameter(d.name)
                kind = kinds.get(node.get_parameter(d.name).type_.value)
                entry = {"type": kind, "low": None, "high": None, "choices": None}
                if descriptor.floating_point_range:
                    r = descriptor.floating_point_range[0]
                    entry["low"], entry["high"] = r.from_value, r.to_value
                if descriptor.integer_range:
                    r = descriptor.integer_range[0]
                    entry["low"], entry["high"] = r.from_value, r.to_value
                match = re.fullmatch(r"one of (.*)", descriptor.additional_constraints or "")
                if match:
                    entry["choices"] = [c.strip() for c in match.group(1).split(",")]
                if kind is None:
                    raise SweepError(
                        f"sweep {sweep.path}: parameter '{d.parameter}': a list parameter cannot be swept"
                    )
                out[d.parameter] = entry
        except SweepError:
            raise
        except Exception as exc:
            raise SweepError(
                f"sweep {sweep.path}: base scenario {sweep.base.path}: node '{node_name}': {exc}"
            ) from exc
        finally:
            if node is not None:
                node.destroy_node()
            context.try_shutdown()
    return out


class _DiscoveryOff:
    """ROS_AUTOMATIC_DISCOVERY_RANGE=OFF while rclpy initialises a context that talks to no one."""

    def __enter__(self):
        import os

        self.old = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "OFF"

    def __exit__(self, *exc):
        import os

        if self.old is None:
            os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
        else:
            os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = self.old


def coerce(sweep: Sweep, parameter: str, value):
    """value as the node's declared type (a double takes 3 as 3.0); SweepError when it cannot be."""
    entry = sweep.declared.get(parameter)
    here = f"sweep {sweep.path}: parameter '{parameter}'"
    if entry is None:
        return value
    kind = entry["type"]
    if kind == "double":
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise SweepError(f"{here}: value {value!r} is not a number (the node declares a double)")
        value = float(value)
    elif kind == "integer":
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise SweepError(f"{here}: value {value!r} is not an integer (the node declares an integer)")
        if value != int(value):
            raise SweepError(f"{here}: value {value!r} is not an integer (the node declares an integer)")
        value = int(value)
    elif kind == "bool":
        if not isinstance(value, (bool, np.bool_)):
            raise SweepError(f"{here}: value {value!r} is not a boolean (the node declares a bool)")
        value = bool(value)
    elif kind == "string":
        if not isinstance(value, str):
            raise SweepError(f"{here}: value {value!r} is not a string (the node declares a string)")
    return value


def check_values(sweep: Sweep, parameter: str, values) -> None:
    """Every value within the node's declared range and choices; SweepError naming the first that is not."""
    entry = sweep.declared.get(parameter)
    if entry is None:
        return
    here = f"sweep {sweep.path}: parameter '{parameter}'"
    if entry["low"] is not None:
        array = np.asarray(values, dtype=float)
        bad = np.nonzero((array < entry["low"]) | (array > entry["high"]))[0]
        if len(bad):
            raise SweepError(
                f"{here}: value {array[bad[0]]!r} (sample {bad[0]}) is outside the node's range "
                f"[{entry['low']}, {entry['high']}]"
            )
    if entry["choices"] is not None:
        for value in dict.fromkeys(values):
            if value not in entry["choices"]:
                raise SweepError(f"{here}: value {value!r} is not one of {', '.join(entry['choices'])}")


def validate_extremes(sweep: Sweep) -> None:
    """The base scenario built by the nodes (validate.validate): all low, all high, each discrete value."""
    from ship_bringup.validate import validate

    for d in sweep.parameters:
        for value in d.extremes():
            value = coerce(sweep, d.parameter, value)
            check_values(sweep, d.parameter, [value])
    cases: list[dict[str, object]] = []
    for end in (0, 1):
        corner = {}
        for d in sweep.parameters:
            values = d.extremes()
            corner[d.parameter] = values[0] if end == 0 or len(values) == 1 else values[-1]
        cases.append(corner)
    for d in sweep.parameters:
        if not d.continuous:
            for value in d.extremes()[1:-1]:
                cases.append({**cases[0], d.parameter: value})
    for case in cases:
        overrides: dict[str, dict[str, object]] = {}
        for parameter, value in case.items():
            node, name = parameter.split(".", 1)
            overrides.setdefault(node, {})[name] = coerce(sweep, parameter, value)
        try:
            with _DiscoveryOff():
                validate(
                    sweep.base,
                    overrides,
                    0,
                    skip=tuple(n for n in sweep.base.nodes if n not in SIMULATED_NODES),
                )
        except ScenarioError as exc:
            text = ", ".join(f"{k} = {v!r}" for k, v in case.items())
            raise SweepError(f"sweep {sweep.path}: the base scenario with {text}: {exc}") from exc


# ---- sampling -----------------------------------------------------------------------------


def design(sweep: Sweep) -> list[dict]:
    """The samples: [{index, seed, parameters: {node.name: value}}], the same for the same file."""
    from scipy.stats import norm, qmc

    rng = np.random.default_rng(np.random.SeedSequence(sweep.seed))
    n = sweep.samples
    drawn: dict[str, list] = {}
    continuous = [d for d in sweep.parameters if d.continuous]
    if continuous:
        if sweep.sampling == "lhs":
            u = qmc.LatinHypercube(d=len(continuous), seed=rng).random(n)
        else:
            u = rng.random((n, len(continuous)))
        for j, d in enumerate(continuous):
            if d.kind == "uniform":
                values = d.low + (d.high - d.low) * u[:, j]
            else:  # the normal truncated to [low, high], by its inverse CDF
                a, b = norm.cdf((d.low - d.mean) / d.std), norm.cdf((d.high - d.mean) / d.std)
                values = d.mean + d.std * norm.ppf(a + (b - a) * u[:, j])
            drawn[d.parameter] = np.clip(values, d.low, d.high).tolist()
    for d in sweep.parameters:
        if d.kind == "integers":
            drawn[d.parameter] = rng.integers(int(d.low), int(d.high), n, endpoint=True).tolist()
        elif d.kind == "choice":
            picks = rng.choice(len(d.values), n, p=d.weights)
            drawn[d.parameter] = [d.values[i] for i in picks]
    grid = sweep.grid
    points = [dict()]
    for d in grid:
        points = [{**p, d.parameter: v} for p in points for v in d.values]
    seeds = np.random.SeedSequence(sweep.seed).spawn(n)
    samples = []
    for i in range(n):
        seed = int(seeds[i].generate_state(1)[0] & 0x7FFFFFFF)
        for point in points:
            values = {d.parameter: drawn[d.parameter][i] for d in sweep.parameters if d.kind != "grid"}
            values |= point
            values = {p: coerce(sweep, p, values[p]) for p in (d.parameter for d in sweep.parameters)}
            sample_seed = values.get("disturbance.seed", seed)
            samples.append({"index": len(samples), "draw": i, "seed": int(sample_seed), "parameters": values})
    for d in sweep.parameters:
        check_values(sweep, d.parameter, [s["parameters"][d.parameter] for s in samples])
    return samples


def sample_overrides(sweep_or_base: Scenario, sample: dict, duration: float | None) -> dict[str, dict]:
    """node -> {dotted name: value}: what a sample changes in the base scenario."""
    overrides: dict[str, dict[str, object]] = {n: {} for n in sweep_or_base.nodes}
    for parameter, value in sample["parameters"].items():
        node, name = parameter.split(".", 1)
        overrides[node][name] = value
    if "disturbance" in overrides and "disturbance.seed" not in sample["parameters"]:
        overrides["disturbance"]["seed"] = int(sample["seed"])
    if "sensors" in overrides and "sensors.seed" not in sample["parameters"]:
        overrides["sensors"]["seed"] = int(sample["seed"])  # its own noise and jitter, as the sea's
    if "estimator" in overrides and "estimator.seed" not in sample["parameters"]:
        overrides["estimator"]["seed"] = int(sample["seed"])  # its start's error, if it has one
    if "sensors" in overrides and "estimator" in overrides:
        for name in ESTIMATOR_FOLLOWS_SENSORS:
            if name in overrides["sensors"] and f"estimator.{name}" not in sample["parameters"]:
                overrides["estimator"][name] = overrides["sensors"][name]
    if duration is not None:
        overrides["plant"]["duration"] = float(duration)
    return overrides


def scenario_text(base: Scenario, overrides: dict[str, dict]) -> str:
    """The base scenario's file with the overrides written in: an ordinary scenario file."""
    data = yaml.safe_load(base.path.read_text(encoding="utf-8"))
    for key, section in data.items():
        node = str(key).rsplit("/", 1)[-1]
        parameters = section["ros__parameters"]
        for name, value in overrides.get(node, {}).items():
            if name in parameters:  # written flat in the file
                parameters[name] = value
                continue
            place = parameters
            *parents, leaf = name.split(".")
            for part in parents:
                place = place.setdefault(part, {})
            place[leaf] = value
    header = f"# {base.name} with {', '.join(f'{n}.{k}' for n, o in overrides.items() for k in o)} replaced\n"
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110)


def write_sample_scenario(base: Scenario, sample: dict, duration: float | None, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(scenario_text(base, sample_overrides(base, sample, duration)), encoding="utf-8")
    return path
