"""`ship-sim benchmark BENCH.yaml --out DIR`: controllers x tasks x conditions x seeds, on one ship.

Is the Udwadia-Kalaba controller better than what a marine engineer would deploy, on the
same ship in the same river?  Each run is a sample of the sweep engine (ship_sweep.engine,
in-process, stepped in batches on Dask): the task's scenario with the controller's section
(the Udwadia-Kalaba path group or constraints with Q^u on, or a `baseline` group, which the
engine builds as the runner does: BaselineControllerNode), the condition's plant and
disturbance parameters and the disturbance seed.  A controller of one's own (`--node
controller=PROGRAM`) runs the same tasks and conditions over the real DDS graph
(ship_bringup.runner.run), scored from its bag (rows `via: dds`).  Every row's metrics are
ship_analysis.scoring.score, from the batch state or from the bag.

Writes DIR/rows.parquet (one row per run), DIR/table.md (mean +- sd over the seeds per
controller x task x condition, the best of each column in bold, failures counted) and
DIR/figures/ (tracks per task, errors against time, metric bars with the seeds' spread, and the
yaw error of Udwadia-Kalaba against the backstepping stand-in for [37]: the paper's Fig. 2).
As they complete, each batch's rows (and each DDS run's) are written as DIR/results/part-*.parquet
(ship_sweep.execution.write_part: complete or absent), so `ship-sim benchmark DIR --resume` keeps
the rows done and runs the rest (DIR/benchmark.json: the file, its text, --seeds and --node; the
sweep's flock on DIR/.sweep.lock: one process writes DIR).

A `tune:` section (ship_sweep.tuning) runs a grid of each baseline's bandwidth and damping on
training seeds first (DIR/tune/results, DIR/tuned_gains.yaml), then its best point on the scored
seeds as rows "NAME (tuned)" beside the rule's.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import dataclasses
import functools
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from .tuning import Tune, TuneError, parse_tune

CONTROLLERS = ("udwadia_kalaba", "los_pid", "los_ismc", "backstepping", "dp_pid")
PATH_LAWS = ("los_pid", "los_ismc", "backstepping")
LABELS = {
    "udwadia_kalaba": "udwadia_kalaba (Q^c + Q^u)",
    "los_pid": "los_pid",
    "los_ismc": "los_ismc",
    "backstepping": "backstepping (stand-in for [37])",
    "dp_pid": "dp_pid",
}
# Q^u as the paper's sec. 6.2 (paper_path_sailing_compensated): the shipped controller, on in every condition
PAPER_COMPENSATION = {
    "enabled": True,
    "switching": "cube",
    "discretisation": "implicit",
    "n": 6,
    "k": 10.0,
    "sigma": 1.0,
    "beta0": 10.0,
    "gamma": 0.035,
    "alpha_c": 2.0,
    "alpha0": 0.01,
    "epsilon": 0.01,
}
KEYS = {"duration", "seeds", "seed", "corridor", "controllers", "tasks", "conditions", "tune"}
TUNED = " (tuned)"  # a tuned baseline's rows: "los_pid (tuned)", the tune's gains on the scored seeds
TUNE = "tune"  # DIR/tune/results: the training runs (parts, as the scored runs'); DIR/tuned_gains.yaml
TUNED_GAINS = "tuned_gains.yaml"
CONDITION_KEYS = {"plant", "disturbance", "actuators"}
# actuators: true: the plant's control_input actuators (the catamaran's set); each controller
# allocates its force to them (Udwadia-Kalaba: actuation.mode constraints, roll last, as
# river_bend_actuated; a baseline: mode generalised).  The engine steps the ideal wrench only,
# so these runs go over the DDS graph (ship_bringup.runner), scored from their bags.
ACTUATION = {
    "udwadia_kalaba": {"mode": "constraints", "actuator_file": "", "weights": {"roll": 0.01}},
    "baseline": {"mode": "generalised", "actuator_file": ""},
}
MAX_SEED = 2**63 - 1
# (column of the table, score key, unit)
COLUMNS = (
    ("cross-track RMS", "cross_track_rms", "m"),
    ("cross-track max", "cross_track_max", "m"),
    ("IAE", "cross_track_iae", "m s"),
    ("late RMS", "cross_track_late_rms", "m"),
    ("late max", "cross_track_late_max", "m"),
    ("late IAE", "cross_track_late_iae", "m s"),
    ("heading RMS", "heading_rms", "rad"),
    ("roll RMS", "roll_rms", "rad"),
    ("roll max", "roll_max", "rad"),
    ("speed RMS", "speed_rms", "m/s"),
    ("∫|τ·ν| dt", "energy", "J"),
    ("TV(τ)", "total_variation", "N, N m"),
    ("in saturation", "saturation_s", "s"),
)


class _Quoted(yaml.SafeDumper):
    """Every string double-quoted: rcl's parameter-file parser reads a bare y or n as a bool."""


_Quoted.add_representer(
    str, lambda dumper, text: dumper.represent_scalar("tag:yaml.org,2002:str", text, style='"')
)


def dump(scenario: dict) -> str:
    """A scenario file's text, as rcl's parameter-file parser reads it back."""
    return yaml.dump(scenario, Dumper=_Quoted, sort_keys=False)


class BenchmarkError(ValueError):
    """A benchmark file or option that cannot run: one line, naming the field."""


@dataclass
class Task:
    name: str
    scenario: object  # ship_bringup.scenario.Scenario
    path: dict | None  # the path group (curve, speed, direction, ...) or None: a set point
    setpoint: list[float] | None  # [x, y, psi] of the start pose, held

    @property
    def kind(self) -> str:
        return "path" if self.path else "station"


@dataclass
class Benchmark:
    file: Path
    duration: float
    seeds: int
    seed: int
    corridor: float
    controllers: list[str]
    tasks: dict[str, Task]
    conditions: dict[str, dict[str, dict]]
    actuated: frozenset = frozenset()  # the conditions through real actuators (over DDS)
    tune: Tune | None = None  # the automatic tune (ship_sweep.tuning), or None


def _number(where: str, value, low: float, integer: bool = False):
    if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)):
        raise BenchmarkError(f"{where}: must be {'an integer' if integer else 'a number'}, got {value!r}")
    if not (math.isfinite(value) and value >= low):
        raise BenchmarkError(f"{where}: must be >= {low:g}, got {value!r}")
    return value


def load_benchmark(file: Path, seeds: int | None = None) -> Benchmark:
    """The benchmark file, checked field by field (BenchmarkError naming the field)."""
    from ship_bringup.scenario import ScenarioError, load_scenario

    where = f"benchmark {file}"
    try:
        data = yaml.safe_load(Path(file).read_text(encoding="utf-8"))
    except OSError as exc:
        raise BenchmarkError(f"{where}: cannot read it: {exc.strerror}") from exc
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise BenchmarkError(f"{where}: not valid YAML: {' '.join(str(exc).split())[:200]}") from exc
    if not isinstance(data, dict):
        raise BenchmarkError(f"{where}: must be a mapping of {', '.join(sorted(KEYS))}")
    unknown = sorted(set(data) - KEYS)
    if unknown:
        raise BenchmarkError(f"{where}: unknown field(s) {', '.join(map(str, unknown))}")
    for key in ("controllers", "tasks", "conditions"):
        if key not in data:
            raise BenchmarkError(f"{where}: {key}: missing")
    duration = float(_number(f"{where}: duration", data.get("duration", 60.0), 0.01))
    n_seeds = _number(f"{where}: seeds", data.get("seeds", 3), 1, integer=True)
    if seeds is not None:
        n_seeds = _number("--seeds", seeds, 1, integer=True)
    first_seed = _number(f"{where}: seed", data.get("seed", 1), 0, integer=True)
    if first_seed + n_seeds - 1 > MAX_SEED:
        raise BenchmarkError(f"{where}: seed: seed + seeds - 1 must be <= {MAX_SEED}")
    corridor = float(_number(f"{where}: corridor", data.get("corridor", 5.0), 1e-9))
    controllers = data["controllers"]
    if not isinstance(controllers, list) or not controllers:
        raise BenchmarkError(f"{where}: controllers: a non-empty list of {', '.join(CONTROLLERS)}")
    for i, name in enumerate(controllers):
        if name not in CONTROLLERS:
            raise BenchmarkError(f"{where}: controllers[{i}]: '{name}' is none of {', '.join(CONTROLLERS)}")
    if len(set(controllers)) != len(controllers):
        raise BenchmarkError(f"{where}: controllers: a controller is named twice")
    tasks_in = data["tasks"]
    if not isinstance(tasks_in, dict) or not tasks_in:
        raise BenchmarkError(f"{where}: tasks: a mapping of task names to {{scenario: NAME_OR_FILE}}")
    tasks: dict[str, Task] = {}
    for name, spec in tasks_in.items():
        at = f"{where}: tasks.{name}"
        if not isinstance(spec, dict) or set(spec) != {"scenario"} or not isinstance(spec["scenario"], str):
            raise BenchmarkError(f"{at}: must be {{scenario: NAME_OR_FILE}}")
        target = spec["scenario"]  # a shipped name, or a file (relative to the benchmark file's folder)
        relative = Path(file).parent / target
        if target.endswith((".yaml", ".yml")) and not Path(target).is_absolute() and relative.exists():
            target = str(relative)
        try:
            scenario = load_scenario(target)
        except ScenarioError as exc:
            raise BenchmarkError(f"{at}.scenario: {exc}") from exc
        tasks[str(name)] = _task(at, str(name), scenario)
    conditions_in = data["conditions"]
    if not isinstance(conditions_in, dict) or not conditions_in:
        raise BenchmarkError(
            f"{where}: conditions: a mapping of condition names to {{plant: .., disturbance: ..}}"
        )
    conditions: dict[str, dict[str, dict]] = {}
    actuated: set[str] = set()
    for name, spec in conditions_in.items():
        at = f"{where}: conditions.{name}"
        spec = {} if spec is None else spec
        if not isinstance(spec, dict):
            raise BenchmarkError(f"{at}: must be a mapping with plant and/or disturbance")
        bad = sorted(set(spec) - CONDITION_KEYS)
        if bad:
            raise BenchmarkError(
                f"{at}: unknown field(s) {', '.join(map(str, bad))} (plant, disturbance, actuators)"
            )
        actuators = spec.pop("actuators", False) if isinstance(spec, dict) else False
        if not isinstance(actuators, bool):
            raise BenchmarkError(f"{at}.actuators: true or false, got {actuators!r}")
        if actuators:
            actuated.add(str(name))
        for key, section in spec.items():
            if not isinstance(section, dict):
                raise BenchmarkError(f"{at}.{key}: must be a mapping of parameters")
        if "seed" in spec.get("disturbance", {}):
            raise BenchmarkError(f"{at}.disturbance.seed: the seeds are the benchmark's (seed, seeds)")
        conditions[str(name)] = {k: dict(v) for k, v in spec.items()}
    try:
        tune = parse_tune(
            data.get("tune"),
            where,
            list(controllers),
            conditions,
            frozenset(actuated),
            range(first_seed, first_seed + n_seeds),
            duration,
        )
    except TuneError as exc:
        raise BenchmarkError(str(exc)) from exc
    bench = Benchmark(
        Path(file),
        duration,
        n_seeds,
        first_seed,
        corridor,
        list(controllers),
        tasks,
        conditions,
        frozenset(actuated),
        tune,
    )
    if not combinations(bench):
        raise BenchmarkError(f"{where}: controllers: none of them does any of the tasks")
    return bench


def _task(at: str, name: str, scenario) -> Task:
    parameters = scenario.parameters
    if "plant" not in parameters or "controller" not in parameters:
        raise BenchmarkError(f"{at}.scenario: {scenario.path} needs a plant and a controller section")
    controller = parameters["controller"]
    if "baseline" in controller:
        raise BenchmarkError(
            f"{at}.scenario: {scenario.path} runs a baseline: a task is the Udwadia-Kalaba scenario of it"
        )
    path = controller.get("path")
    pose = parameters["plant"].get("initial_pose", [0.0] * 6)
    setpoint = None
    if path is None:
        setpoint = [float(pose[0]), float(pose[1]), float(pose[5])]
    elif not isinstance(path, dict) or "curve" not in path:
        raise BenchmarkError(f"{at}.scenario: {scenario.path}: controller path group without a curve")
    return Task(name, scenario, dict(path) if path else None, setpoint)


def applies(controller: str, task: Task) -> bool:
    """Which controller does which task: the path laws a path, dp_pid a set point, Udwadia-Kalaba both."""
    if controller in PATH_LAWS:
        return task.kind == "path"
    if controller == "dp_pid":
        return task.kind == "station"
    return True


def combinations(bench: Benchmark) -> list[tuple[str, str, str]]:
    return [
        (c, t, k)
        for t, task in bench.tasks.items()
        for k in bench.conditions
        for c in bench.controllers
        if applies(c, task)
    ]


def seeds_of(bench: Benchmark, condition: str) -> list[int]:
    """The disturbance seeds of a condition; one run (seed 0) when it has no disturbance to seed."""
    if "disturbance" in bench.conditions[condition]:
        return list(range(bench.seed, bench.seed + bench.seeds))
    return [0]


def _merge(base: dict, extra: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in extra.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def controller_section(controller: str, task: Task) -> dict:
    """The controller's ros__parameters for a task (a baseline: the `baseline` group the runner reads)."""
    section = task.scenario.parameters["controller"]
    if controller == "udwadia_kalaba":
        return _merge(section, {"compensation": PAPER_COMPENSATION})
    roll = section.get("constraints", {}).get("roll", {})
    law = {
        "law": controller,
        "roll_alpha": float(roll.get("alpha", 4.0)),
        "roll_beta": float(roll.get("beta", 4.0)),
    }
    if controller == "dp_pid":
        return {"baseline": law | {"dp": {"setpoint": task.setpoint, "alpha": 1.0, "beta": 2.0}}}
    return {"baseline": law, "path": copy.deepcopy(task.path)}


def scenario_of(bench: Benchmark, controller: str | None, task: str, condition: str) -> dict:
    """The scenario (a dict) of one run; controller None: the task's own section (a --node replaces it)."""
    t = bench.tasks[task]
    cond = bench.conditions[condition]
    plant = _merge(t.scenario.parameters["plant"], cond.get("plant", {}))
    plant["duration"] = bench.duration
    disturbed = "disturbance" in cond
    plant["required_inputs"] = ["control", "disturbance"] if disturbed else ["control"]
    out = {"/**/plant": {"ros__parameters": plant}}
    section = controller_section(controller, t) if controller else t.scenario.parameters["controller"]
    if condition in bench.actuated:
        plant["control_input"], plant["actuator_file"] = "actuators", ""
        if controller:
            kind = "udwadia_kalaba" if controller == "udwadia_kalaba" else "baseline"
            actuation = copy.deepcopy(ACTUATION[kind]) | {"dt": float(plant.get("dt", 0.01))}
            if kind == "udwadia_kalaba" and "roll" not in section.get("constraints", {}).get("names", []):
                actuation.pop("weights")
            section = section | {"actuation": actuation}
    out["/**/controller"] = {"ros__parameters": section}
    if disturbed:
        out["/**/disturbance"] = {"ros__parameters": copy.deepcopy(cond["disturbance"])}
    out["/**/recorder"] = {
        "ros__parameters": {"clients": ["controller"] + (["disturbance"] if disturbed else [])}
    }
    return out


def score_spec(bench: Benchmark, task: str) -> dict:
    """The scoring of a task's runs; its wrench_limit is the catamaran's actuators' reach at the
    task's speed (tuning.attainable_wrench): score.beyond_reach, what the tune's feasibility reads."""
    t = bench.tasks[task]
    if t.path:
        speed = float(t.path.get("speed", 1.0))
        return {
            "path": {
                "curve": t.path["curve"],
                "speed": speed,
                "direction": int(t.path.get("direction", 1)),
            },
            "corridor": bench.corridor,
            "wrench_limit": _reach(speed),
        }
    return {"setpoint": t.setpoint, "corridor": bench.corridor, "wrench_limit": _reach(0.0)}


@functools.lru_cache(maxsize=16)
def _reach_cached(speed: float) -> str:
    from .tuning import attainable_wrench

    return json.dumps(attainable_wrench(speed))


def _reach(speed: float) -> dict:
    return json.loads(_reach_cached(speed))


def _run(
    bench: Benchmark,
    index: int,
    name: str,
    task: str,
    condition: str,
    seed: int,
    text: str,
    controller: dict,
    parameters: dict,
    via: str = "in-process",
) -> dict:
    """One engine task: the scenario text, the seed and the controller node's own -p overrides."""
    disturbed = "disturbance" in bench.conditions[condition]
    return {
        "index": index,
        "draw": index,
        "seed": seed,
        "parameters": parameters,
        "labels": {
            "controller": name,
            "label": _label(name),
            "task": task,
            "condition": condition,
            "via": via,
        },
        "scenario_text": text,
        "overrides": {"plant": {}, "controller": controller}
        | ({"disturbance": {"seed": seed}} if disturbed else {}),
        "score": score_spec(bench, task),
    }


def plan(
    bench: Benchmark, tuned: dict[tuple[str, str], tuple[float, float]] | None = None
) -> list[list[dict]]:
    """The engine's tasks, one chunk per controller x task: every condition's seeds stepped together
    (one batch, one law of N ships: a batch gives each run what it gives alone, tested).

    A tuned baseline (tune.controllers) has a second chunk, "NAME (tuned)": the same runs at the
    tune's point of (controller, task) in tuned (bandwidth, damping factors; missing: the rule's),
    its indices right after its rule runs'.  The indices do not depend on tuned, so a resumed
    benchmark knows which runs it has before its tune is done."""
    from .tuning import pairs_at

    tuned = tuned or {}
    chunks: dict[tuple[str, str], list[dict]] = {}
    index = 0
    for controller, task, condition in combinations(bench):
        if condition in bench.actuated:  # over DDS (actuated_jobs): the engine steps the ideal wrench
            continue
        text = dump(scenario_of(bench, controller, task, condition))
        names = [(controller, None)]
        if bench.tune is not None and controller in bench.tune.controllers:
            names.append((controller + TUNED, tuned.get((controller, task), (1.0, 1.0))))
        for name, point in names:
            section = controller_section(controller, bench.tasks[task])
            overrides = pairs_at(controller, section, *point) if point else {}
            parameters = {"bandwidth": point[0], "damping": point[1]} if point else {}
            chunk = chunks.setdefault((name, task), [])
            for seed in seeds_of(bench, condition):
                chunk.append(_run(bench, index, name, task, condition, seed, text, overrides, parameters))
                index += 1
    return list(chunks.values())


def tune_plan(bench: Benchmark) -> list[list[dict]]:
    """The tune's training runs (DIR/tune), one chunk per tuned controller x task: every grid point x
    tune condition x training seed, stepped as one batch (each ship its own gains)."""
    from .tuning import pairs_at

    tune = bench.tune
    if tune is None:
        return []
    short = dataclasses.replace(bench, duration=tune.duration)
    chunks = []
    index = 0
    for task_name, task in bench.tasks.items():
        for controller in tune.controllers:
            if not applies(controller, task):
                continue
            section = controller_section(controller, task)
            chunk = []
            for condition in tune.conditions:
                text = dump(scenario_of(short, controller, task_name, condition))
                for point in tune.points():
                    parameters = {"bandwidth": point[0], "damping": point[1]}
                    overrides = pairs_at(controller, section, *point)
                    for seed in tune.seeds:
                        chunk.append(
                            _run(
                                short,
                                index,
                                controller,
                                task_name,
                                condition,
                                seed,
                                text,
                                overrides,
                                parameters,
                                via=TUNE,
                            )
                        )
                        index += 1
            chunks.append(chunk)
    return chunks


def check(bench: Benchmark, chunks: list[list[dict]]) -> None:
    """Every run's nodes built once, in-process, before any runs: a bad parameter refused naming the run."""
    from .engine import build_task, building

    with building():
        firsts = {
            (t["labels"]["controller"], t["labels"]["task"], t["labels"]["condition"]): t
            for c in chunks
            for t in reversed(c)
            if not t["labels"]["controller"].endswith(TUNED)  # before the tune: the rule's runs again
        }
        for job in actuated_jobs(bench):  # the DDS runs' nodes too, built here the same way
            key = (job["controller"], job["task"], job["condition"])
            firsts.setdefault(
                key,
                {
                    "labels": dict(zip(("controller", "task", "condition"), key, strict=True)),
                    "scenario_text": dump(job["scenario"]),
                    "overrides": {"plant": {}, "controller": {}}
                    | (
                        {"disturbance": {"seed": job["seed"]}} if "/**/disturbance" in job["scenario"] else {}
                    ),
                },
            )
        for chunk in tune_plan(bench):  # the tune's largest gains (the last point of the grid)
            last = chunk[-1]
            labels = last["labels"]
            firsts.setdefault((labels["controller"], labels["task"], f"{labels['condition']}, tune"), last)
        for task in firsts.values():
            labels = task["labels"]
            try:
                build_task(task)
            except Exception as exc:  # the node's own one-line reason
                reason = " ".join(str(exc).split())
                raise BenchmarkError(
                    f"benchmark {bench.file}: conditions.{labels['condition']} with tasks.{labels['task']} "
                    f"and {labels['controller']}: {reason}"
                ) from exc


# ---- running -----------------------------------------------------------------------------


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int):
    """One Dask client (a running scheduler's, or a LocalCluster) for the tune and the scored runs."""
    from .execution import _client

    client, cluster = _client(scheduler, workers)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_in_process(
    chunks: list[list[dict]], client, scheduler: str | None, out: Path | None = None
) -> list[dict]:
    """The chunks on Dask; with out, each chunk's rows written as a part (out/results) as it completes."""
    from distributed import as_completed

    from .execution import run_tasks, write_part

    if not chunks:
        return []
    parent = None if scheduler else os.getpid()
    rows: list[dict] = []
    futures = [client.submit(run_tasks, chunk, parent, True, pure=False) for chunk in chunks]
    for future in as_completed(futures):
        done = future.result()
        if out is not None:
            write_part(out, done)
        rows += done
    return rows


def _todo(chunks: list[list[dict]], done: set[int]) -> list[list[dict]]:
    todo = [[t for t in chunk if t["index"] not in done] for chunk in chunks]
    return [chunk for chunk in todo if chunk]


def tune_results(bench: Benchmark, rows: list[dict]) -> dict[tuple[str, str], dict]:
    """(controller, task) -> the tune's outcome from its training rows: the objective of every grid
    point, the rule's and the tuned point's (tuning.best: the lowest, a tie keeps the rule)."""
    from .tuning import best, failed, infeasible, objective

    tune = bench.tune
    by: dict[tuple[str, str], dict[tuple[float, float], list[dict]]] = {}
    for r in rows:
        point = (r["param.bandwidth"], r["param.damping"])
        by.setdefault((r["controller"], r["task"]), {}).setdefault(point, []).append(r)
    out = {}
    for key, points in by.items():
        reach = tune.max_beyond_reach
        values = {p: objective(points[p], tune.objective, tune.failure_penalty, reach) for p in tune.points()}
        chosen = best(values)
        out[key] = {
            "point": chosen,
            "rule": values[(1.0, 1.0)],
            "tuned": values[chosen],
            "grid": values,
            "failed": {p: sum(failed(r, tune.objective) for r in points[p]) for p in tune.points()},
            "infeasible": {p: sum(infeasible(r, reach) for r in points[p]) for p in tune.points()},
            "beyond_reach": {p: _largest(points[p], "score.beyond_reach") for p in tune.points()},
        }
    return out


def _largest(rows: list[dict], key: str) -> float:
    """The largest finite row[key] of the rows (NaN if none has one)."""
    values = [float(r[key]) for r in rows if r.get(key) is not None and math.isfinite(float(r[key]))]
    return max(values) if values else float("nan")


def write_tuned_gains(bench: Benchmark, results: dict[tuple[str, str], dict], out: Path) -> Path:
    """DIR/tuned_gains.yaml: per tuned controller x task the chosen factors, the pairs they give the
    law, its own gains there, and the objective of the rule and of the tuned point on the training seeds."""
    from .tuning import at_edge, at_reach, law_gains, lookup, pair_names, pairs_at

    tune = bench.tune
    doc = {
        "objective": f"mean score.{tune.objective} over the training runs; a failed run counts "
        f"{tune.failure_penalty:g}, and so does an infeasible one",
        "feasibility": f"a training run whose ideal wrench is beyond the actuators' reach (reach, N and "
        f"N m) on surge, sway or yaw for more than {tune.max_beyond_reach:g} of its steps is infeasible "
        f"(counts failure_penalty)",
        "reach": {t: score_spec(bench, t)["wrench_limit"] for t in bench.tasks},
        "conditions": list(tune.conditions),
        "training_seeds": list(tune.seeds),
        "duration_s": tune.duration,
        "bandwidth": list(tune.bandwidth),
        "damping": list(tune.damping),
        "tuned": {},
    }
    for (controller, task), result in sorted(results.items()):
        section = controller_section(controller, bench.tasks[task])
        b, d = result["point"]
        pairs = {name: lookup(section, name) for pair in pair_names(controller) for name in pair}
        tuned_pairs = pairs_at(controller, section, b, d) or pairs  # {} at the rule: its own
        tuned_section = _with_pairs(section, tuned_pairs)
        doc["tuned"].setdefault(controller, {})[task] = {
            "bandwidth": b,
            "damping": d,
            "rule_objective": result["rule"],
            "tuned_objective": result["tuned"],
            "rule_pairs": pairs,
            "tuned_pairs": tuned_pairs,
            "tuned_gains": law_gains(controller, tuned_section),
            "at_edge": at_edge(tune, (b, d)),
            "at_reach": at_reach(tune, (b, d), result["infeasible"]),
            "feasible": result["infeasible"][(b, d)] == 0,  # false: no grid point was, the rule is kept
            "grid": [
                {
                    "bandwidth": p[0],
                    "damping": p[1],
                    "objective": v,
                    "failed": result["failed"][p],
                    "infeasible": result["infeasible"][p],
                    "beyond_reach_max": result["beyond_reach"][p],
                }
                for p, v in result["grid"].items()
            ],
        }
    path = out / TUNED_GAINS
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


def _say_edges(bench: Benchmark, results: dict[tuple[str, str], dict]) -> None:
    """A line on stderr for the tuned points at an edge of the grid (tuned_gains.yaml: at_edge), and one
    for those where no point was within the actuators' reach (feasible: false)."""
    from .tuning import at_edge

    nowhere = [f"{c} on {t}" for (c, t), r in sorted(results.items()) if r["infeasible"][r["point"]]]
    if nowhere:
        print(
            f"ship-sim benchmark: tune: no grid point within the actuators' reach (the rule's gains kept; "
            f"{TUNED_GAINS}: feasible): {', '.join(nowhere)}",
            file=sys.stderr,
            flush=True,
        )
    edges = [f"{c} on {t}" for (c, t), r in sorted(results.items()) if at_edge(bench.tune, r["point"])]
    if edges:
        print(
            f"ship-sim benchmark: tune: at an edge of the grid (the objective may fall beyond it; "
            f"{TUNED_GAINS}: at_edge): {', '.join(edges)}",
            file=sys.stderr,
            flush=True,
        )


def _with_pairs(section: dict, pairs: dict[str, float]) -> dict:
    """The controller section with the dotted parameters in pairs set (a copy)."""
    out = copy.deepcopy(section)
    for dotted, value in pairs.items():
        *groups, key = dotted.split(".")
        node = out
        for g in groups:
            node = node[g]
        node[key] = value
    return out


def run_dds(
    bench: Benchmark,
    name: str,
    program: list[str],
    out: Path,
    first_index: int,
    done: set[int] = frozenset(),
    write: bool = False,
) -> list[dict]:
    """The stranger's controller on every task and ideal-wrench condition over the DDS graph, scored
    from its bags.  Runs whose index is in done are skipped (--resume); write: each row a part."""
    stem = Path(program[-1]).stem
    label = f"node:{stem}"
    jobs = [
        {
            "controller": label,
            "label": f"{label} (over DDS)",
            "task": task,
            "condition": condition,
            "seed": seed,
            "scenario": scenario_of(bench, None, task, condition),
            "programs": {name: program},
            "folder": f"{stem}-{task}-{condition}-s{seed}",
        }
        for task in bench.tasks
        for condition in bench.conditions
        if condition not in bench.actuated
        for seed in seeds_of(bench, condition)
    ]
    return _over_dds(bench, jobs, out, first_index, done, write)


def actuated_jobs(bench: Benchmark) -> list[dict]:
    """The shipped controllers' runs in the actuated conditions (over DDS: the engine has no actuators)."""
    return [
        {
            "controller": controller,
            "label": _label(controller),
            "task": task,
            "condition": condition,
            "seed": seed,
            "scenario": scenario_of(bench, controller, task, condition),
            "programs": None,
            "folder": f"{controller}-{task}-{condition}-s{seed}",
        }
        for controller, task, condition in combinations(bench)
        if condition in bench.actuated
        for seed in seeds_of(bench, condition)
    ]


def _over_dds(
    bench: Benchmark, jobs: list[dict], out: Path, first_index: int, done: set[int], write: bool
) -> list[dict]:
    """Each job a run of the DDS graph (ship_bringup.runner), scored from its bag.  Through actuators
    the energy and TV are of what the actuators delivered (the plant's actuators/wrench), and
    saturation_s is the time with at least one actuator force variable at a bound of what it can
    reach in the step (amplitude or rate: the allocation's own flag on control/actuation);
    saturated_mean the mean number of such variables per step."""
    import shutil

    import numpy as np

    from ship_analysis.analysis import read_actuation, read_bag
    from ship_analysis.scoring import bag_arrays, score, track
    from ship_bringup.runner import run
    from ship_bringup.scenario import load_scenario

    from .execution import write_part

    rows = []
    for index, job in enumerate(jobs, start=first_index):
        if index in done:
            continue
        start = time.perf_counter()
        folder = out / "dds" / job["folder"]
        if folder.exists():  # a run cut short before its row was written: run again
            shutil.rmtree(folder)
        folder.parent.mkdir(parents=True, exist_ok=True)
        scenario, seed, task = job["scenario"], job["seed"], job["task"]
        if "/**/disturbance" in scenario:
            scenario["/**/disturbance"]["ros__parameters"]["seed"] = seed
        actuated = job["condition"] in bench.actuated
        file = folder.parent / f"{folder.name}.yaml"
        file.write_text(dump(scenario), encoding="utf-8")
        row = {
            "index": index,
            "draw": index,
            "seed": seed,
            "controller": job["controller"],
            "label": job["label"],
            "task": task,
            "condition": job["condition"] + (" (actuated)" if actuated else ""),
            "via": "dds",
        }
        result = run(load_scenario(str(file)), folder, programs=job["programs"], wall_timeout=1800.0)
        bag = folder / "bag"
        try:
            data = read_bag(bag)
            odom_t, states = data.odom.t, data.odom.values
            # through actuators: what they delivered (the plant's actuators/wrench), not the demand
            w = data.wrenches.get("actuators/wrench" if actuated else "control/wrench")
            tau = bag_arrays(odom_t, w.t, w.values) if w is not None else np.zeros((len(odom_t), 6))
            scores = score(
                odom_t, states, tau, score_spec(bench, task), bench.corridor, duration_s=bench.duration
            )
            if actuated:
                t_a, saturated = read_actuation(bag)
                # each step's command held until the next (the last: not at all), as energy counts it
                held = saturated[:-1]
                scores["saturation_s"] = float(np.sum(np.diff(t_a)[held > 0])) if t_a.size else float("nan")
                scores["saturated_mean"] = float(held.mean()) if held.size else float("nan")
            row |= {f"score.{k}": v for k, v in scores.items()}
            row |= track(odom_t, states, score_spec(bench, task))
            row["status"] = "ok" if result.ok else "failed"
            row["reason"] = "; ".join(f"{n}: {why}" for n, why in result.failures.items())[:2000]
        except Exception as exc:
            row |= {
                "status": "error",
                "reason": " ".join(str(exc).split())[:2000],
                "score.failed": True,
                "score.failure": "no bag",
            }
        row["bag"] = str(bag)
        row["wall_s"] = time.perf_counter() - start
        if write:
            write_part(out, [row])
        rows.append(row)
    return rows


def write_rows(out: Path, rows: list[dict]) -> Path:
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns: dict[str, None] = {}
    for row in rows:
        columns |= dict.fromkeys(row)
    table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
    path = out / "rows.parquet"
    pq.write_table(table, path)
    return path


# ---- the table and the figures -------------------------------------------------------------


def _groups(rows: list[dict]) -> dict[tuple[str, str], dict[str, list[dict]]]:
    """(task, condition) -> controller label -> its rows, in the order first seen."""
    out: dict[tuple[str, str], dict[str, list[dict]]] = {}
    for row in sorted(rows, key=lambda r: r["index"]):
        out.setdefault((row["task"], row["condition"]), {}).setdefault(row["controller"], []).append(row)
    return out


def _label(controller: str) -> str:
    """A row's name in the table; tuned: "backstepping (stand-in for [37], tuned)"."""
    if controller.endswith(TUNED):
        base = LABELS.get(controller[: -len(TUNED)], controller[: -len(TUNED)])
        return base[:-1] + ", tuned)" if base.endswith(")") else base + TUNED
    return LABELS.get(controller, controller)


def _stats(rows: list[dict], key: str) -> tuple[float, float]:
    import numpy as np

    values = np.array([r.get(f"score.{key}") for r in rows], dtype=float)
    values = values[np.isfinite(values)]
    if not values.size:
        return float("nan"), float("nan")
    return float(values.mean()), float(values.std(ddof=1)) if values.size > 1 else 0.0


def _fmt(mean: float, sd: float) -> str:
    if not math.isfinite(mean):
        return "—"
    return f"{mean:.3g} ± {sd:.2g}"


def table(rows: list[dict]) -> str:
    """Markdown: one line per task x condition x controller, mean ± sd over the seeds, best in bold.
    A column no row has (time in saturation, without an actuated condition) is left out."""
    import numpy as np

    shown = [
        c
        for c in COLUMNS
        if any(np.isfinite(float(r[f"score.{c[1]}"])) for r in rows if r.get(f"score.{c[1]}") is not None)
    ]
    head = ["task", "condition", "controller", "via", "runs", "failed"] + [f"{c} ({u})" for c, _, u in shown]
    lines = [
        "| " + " | ".join(head) + " |",
        "| " + " | ".join(["---"] * 4 + ["---:"] * (len(head) - 4)) + " |",
    ]
    for (task, condition), by_controller in _groups(rows).items():
        stats = {c: {key: _stats(rs, key) for _, key, _ in shown} for c, rs in by_controller.items()}
        best = {}
        for _, key, _ in shown:
            means = [s[key][0] for s in stats.values() if math.isfinite(s[key][0])]
            best[key] = min(means) if means and len(stats) > 1 else None
        for controller, rs in by_controller.items():
            failed = [r for r in rs if r.get("score.failed") or r.get("status") == "error"]
            when = [r.get("score.failed_at_s") for r in failed if r.get("score.failed_at_s") is not None]
            failed_text = f"{len(failed)}" + (
                f" (from {min(when):.3g} s)" if when and all(math.isfinite(w) for w in when) else ""
            )
            cells = [task, condition, _label(controller), rs[0].get("via", ""), str(len(rs)), failed_text]
            for _, key, _ in shown:
                mean, sd = stats[controller][key]
                text = _fmt(mean, sd)
                cells.append(f"**{text}**" if best[key] is not None and mean == best[key] else text)
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def figures(rows: list[dict], bench: Benchmark, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ship_recorder.frames import path_function

    folder = out / "figures"
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    groups = _groups(rows)
    for task_name, task in bench.tasks.items():
        conditions = [k for (t, k) in groups if t == task_name]  # as first seen: ideal, then actuated
        if not conditions:
            continue
        fig, axes = plt.subplots(1, len(conditions), figsize=(6 * len(conditions), 5), squeeze=False)
        for ax, condition in zip(axes[0], conditions, strict=True):
            xs, ys = [], []
            for controller, rs in groups[(task_name, condition)].items():
                for j, r in enumerate(rs):
                    x, y = r.get("track.x"), r.get("track.y")
                    if x is None:
                        continue
                    xs += list(x)
                    ys += list(y)
                    ax.plot(
                        y,
                        x,
                        lw=1.0,
                        alpha=0.9 if j == 0 else 0.35,
                        label=_label(controller) if j == 0 else None,
                        color=None if j == 0 else ax.lines[-1].get_color(),
                    )
            if xs:
                pad = 2.0
                x0, x1, y0, y1 = min(xs) - pad, max(xs) + pad, min(ys) - pad, max(ys) + pad
                if task.path:
                    f, _ = path_function(task.path["curve"])
                    gx, gy = np.meshgrid(np.linspace(x0, x1, 400), np.linspace(y0, y1, 400))
                    ax.contour(gy, gx, f(gx, gy), levels=[0.0], colors="k", linewidths=0.8, linestyles="--")
                else:
                    ax.plot(task.setpoint[1], task.setpoint[0], "k+", ms=12)
            ax.set_title(f"{task_name}, {condition} (all seeds)")
            ax.set_xlabel("east y (m)")
            ax.set_ylabel("north x (m)")
            ax.set_aspect("equal", adjustable="datalim")
            ax.legend(fontsize=7)
        fig.tight_layout()
        path = folder / f"tracks-{task_name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    for task_name in bench.tasks:
        conditions = [k for (t, k) in groups if t == task_name]  # as first seen: ideal, then actuated
        if not conditions:
            continue
        fig, axes = plt.subplots(1, len(conditions), figsize=(6 * len(conditions), 4), squeeze=False)
        for ax, condition in zip(axes[0], conditions, strict=True):
            for controller, rs in groups[(task_name, condition)].items():
                color = None
                for j, r in enumerate(rs):
                    if r.get("track.t") is None:
                        continue
                    e = np.maximum(np.abs(np.array(r["track.cross_track"], dtype=float)), 1e-16)
                    (line,) = ax.semilogy(
                        r["track.t"],
                        e,
                        lw=0.8,
                        alpha=0.9 if j == 0 else 0.35,
                        color=color,
                        label=_label(controller) if j == 0 else None,
                    )
                    color = line.get_color()
            ax.axhline(bench.corridor, color="k", lw=0.6, ls=":")
            ax.set_title(f"{task_name}, {condition} (all seeds; dotted: the corridor)", fontsize=9)
            ax.set_xlabel("t (s)")
            what = "|cross-track error|" if bench.tasks[task_name].path else "distance to the set point"
            ax.set_ylabel(f"{what} (m)")
            ax.legend(fontsize=7)
        fig.tight_layout()
        path = folder / f"errors-{task_name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    # the paper's Fig. 2 counterpart: yaw (heading) error against time, Udwadia-Kalaba against the
    # backstepping stand-in for [37], one panel per condition (the fig2 task's is Fig. 2's own case)
    for task_name, task in bench.tasks.items():
        conditions = [k for (t, k) in groups if t == task_name]  # as first seen: ideal, then actuated
        pair = [
            c
            for c in ("udwadia_kalaba", "backstepping", "backstepping" + TUNED)
            if any(c in groups[(task_name, k)] for k in conditions)
        ]
        if not task.path or not conditions or len(pair) < 2 or "udwadia_kalaba" not in pair:
            continue
        fig, axes = plt.subplots(1, len(conditions), figsize=(6 * len(conditions), 4), squeeze=False)
        for ax, condition in zip(axes[0], conditions, strict=True):
            for controller in pair:
                color = None
                for j, r in enumerate(groups[(task_name, condition)].get(controller, [])):
                    if r.get("track.heading_error") is None:
                        continue
                    e = np.abs(np.array(r["track.heading_error"], dtype=float))
                    (line,) = ax.semilogy(
                        r["track.t"],
                        np.maximum(e, 1e-16),
                        lw=0.8,
                        alpha=0.9 if j == 0 else 0.35,
                        color=color,
                        label=_label(controller) if j == 0 else None,
                    )
                    color = line.get_color()
            ax.set_title(f"{task_name}, {condition}: yaw error (all seeds; 1e-16: zero)", fontsize=9)
            ax.set_xlabel("t (s)")
            ax.set_ylabel("|ψ − ψ_path| (rad)")
            ax.legend(fontsize=7)
        fig.tight_layout()
        path = folder / f"yaw-{task_name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    shown = (
        ("cross-track RMS (m)", "cross_track_rms"),
        ("late cross-track max (m)", "cross_track_late_max"),
        ("∫|τ·ν| dt (J)", "energy"),
        ("TV(τ)", "total_variation"),
    )
    for task_name in bench.tasks:
        conditions = [k for (t, k) in groups if t == task_name]  # as first seen: ideal, then actuated
        if not conditions:
            continue
        controllers = list(dict.fromkeys(c for k in conditions for c in groups[(task_name, k)]))
        fig, axes = plt.subplots(1, len(shown), figsize=(4.5 * len(shown), 4), squeeze=False)
        width = 0.8 / max(1, len(conditions))
        for ax, (title, key) in zip(axes[0], shown, strict=True):
            for j, condition in enumerate(conditions):
                means, sds, lows = [], [], []
                for c in controllers:
                    rs = groups[(task_name, condition)].get(c, [])
                    m, s = _stats(rs, key) if rs else (float("nan"), float("nan"))
                    values = np.array([r.get(f"score.{key}") for r in rs], dtype=float)
                    means.append(m)
                    sds.append(s)
                    lows.append(np.nanmin(values) if values.size else float("nan"))
                x = np.arange(len(controllers)) + j * width
                ax.bar(x, means, width, label=condition, alpha=0.8)
                for i, c in enumerate(controllers):
                    values = [r.get(f"score.{key}") for r in groups[(task_name, condition)].get(c, [])]
                    ax.plot([x[i]] * len(values), values, "k.", ms=3)
            ax.set_yscale("log")
            ax.set_xticks(np.arange(len(controllers)) + width * (len(conditions) - 1) / 2)
            ax.set_xticklabels([_label(c).replace(" (", "\n(") for c in controllers], fontsize=6, rotation=30)
            ax.set_title(title, fontsize=9)
            ax.legend(fontsize=7)
        fig.suptitle(f"{task_name}: mean over seeds (bars), each seed (dots)")
        fig.tight_layout()
        path = folder / f"bars-{task_name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


# ---- the verb --------------------------------------------------------------------------------


def add_parser(sub) -> None:
    p = sub.add_parser(
        "benchmark",
        help="controllers x tasks x conditions x seeds on the same ship: rows, table.md, figures",
        description="ship-sim benchmark BENCH.yaml --out DIR [--seeds N] [--scheduler ADDR] "
        "[--node controller=PROGRAM]; ship-sim benchmark DIR --resume",
    )
    p.add_argument(
        "file", type=Path, help="a benchmark file (benchmarks/controllers.yaml); with --resume: its --out"
    )
    p.add_argument("--out", type=Path, help="output folder, new or empty")
    p.add_argument(
        "--resume",
        action="store_true",
        help="ship-sim benchmark DIR --resume: keep the rows DIR has, run the rest, write the table",
    )
    p.add_argument(
        "--seeds", type=int, help="disturbance seeds per condition with a disturbance (default: the file's)"
    )
    p.add_argument(
        "--scheduler", help="a running Dask scheduler, e.g. tcp://host:8786 (default: a LocalCluster)"
    )
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="LocalCluster worker processes")
    p.add_argument(
        "--node",
        action="append",
        default=[],
        metavar="controller=PROGRAM",
        help="also score this controller (FILE.py or -m MODULE) on every task and condition over the DDS "
        "graph (its rows: via dds)",
    )


SAVED = "benchmark.json"  # DIR/benchmark.json: what --resume needs (the file, its text, --seeds, --node)


def _resumed(args) -> tuple[Path, argparse.Namespace]:
    """(DIR, the run's own arguments) of `ship-sim benchmark DIR --resume`, from DIR/benchmark.json."""
    out = args.file
    if args.out is not None and args.out.resolve() != out.resolve():
        raise BenchmarkError(
            f"--resume: give the folder alone (ship-sim benchmark DIR --resume), not --out {args.out}"
        )
    if args.node or args.seeds is not None:
        raise BenchmarkError("--resume: --seeds and --node are the run's own (DIR/benchmark.json)")
    try:
        saved = json.loads((out / SAVED).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise BenchmarkError(f"--resume: {out} holds no benchmark ({SAVED} missing or unreadable)") from None
    file = Path(saved["file"])
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as exc:
        raise BenchmarkError(f"--resume: the benchmark file {file}: {exc.strerror}") from None
    if text != saved["text"]:
        raise BenchmarkError(f"--resume: {file} changed since {out} was started; start a new --out")
    return out, argparse.Namespace(
        **{**vars(args), "file": file, "out": out, "seeds": saved["seeds"], "node": saved["node"]}
    )


def main(args) -> int:
    """Exit 0 done, 2 a bad benchmark file or option (nothing run)."""
    from ship_bringup.runner import RunError, check_program, node_program

    from .execution import Claim, SweepError, read_rows

    start = time.perf_counter()
    claim = None
    args = argparse.Namespace(**({"resume": False} | vars(args)))
    try:
        if args.resume:
            _, args = _resumed(args)
        elif args.out is None:
            raise BenchmarkError("--out: required (a new or empty folder)")
        programs = []
        for spec in args.node:
            try:
                name, program = node_program(spec)
                check_program(name, program)  # the runner's own check: a file to read, a module to import
            except RunError as exc:
                raise BenchmarkError(str(exc)) from exc
            if name != "controller":
                raise BenchmarkError(
                    f"--node {spec}: only the controller is benchmarked (controller=PROGRAM)"
                )
            programs.append((name, program))
        if args.workers < 1:
            raise BenchmarkError("--workers: must be >= 1")
        if not args.resume and args.out.exists() and (not args.out.is_dir() or any(args.out.iterdir())):
            raise BenchmarkError(f"--out {args.out}: exists and is not an empty folder (--resume?)")
        bench = load_benchmark(args.file, args.seeds)
        chunks = plan(bench)
        check(bench, chunks)
        if args.scheduler:
            from .execution import connect

            connect(args.scheduler).close()
        claim = Claim(args.out, new=not args.resume)  # the sweep's flock: one process writes DIR
    except BenchmarkError as exc:
        print(f"ship-sim benchmark: {exc}", file=sys.stderr)
        return 2
    except SweepError as exc:
        print(f"ship-sim benchmark: {exc}".replace("another sweep", "another benchmark"), file=sys.stderr)
        return 2
    except Exception as exc:  # connect's SweepError and the like: one line
        print(f"ship-sim benchmark: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    try:
        out = args.out
        if not args.resume:
            saved = {
                "file": str(Path(args.file).resolve()),
                "text": Path(args.file).read_text(encoding="utf-8"),
                "seeds": args.seeds,
                "node": list(args.node),
            }
            (out / SAVED).write_text(json.dumps(saved, indent=1), encoding="utf-8")
        for tmp in (out / "results").glob(".part-*.tmp") if (out / "results").exists() else []:
            tmp.unlink()  # a part a kill left half written is no result
        for tmp in (out / TUNE / "results").glob(".part-*.tmp") if (out / TUNE / "results").exists() else []:
            tmp.unlink()
        done = {r["index"] for r in read_rows(out)}
        training = tune_plan(bench)
        tune_done = {r["index"] for r in read_rows(out / TUNE)}
        tune_todo = _todo(training, tune_done)
        runs = sum(len(c) for c in chunks)
        with contextlib.ExitStack() as stack:
            client = None
            if tune_todo or _todo(chunks, done):
                client = stack.enter_context(dask_client(args.scheduler, args.workers))
            if training:
                print(
                    f"ship-sim benchmark: tune: {sum(len(c) for c in tune_todo)} of "
                    f"{sum(len(c) for c in training)} training runs (seeds "
                    f"{', '.join(map(str, bench.tune.seeds))}, never scored) in-process on Dask"
                    + (f"; {len(tune_done)} kept" if args.resume else ""),
                    file=sys.stderr,
                    flush=True,
                )
                run_in_process(tune_todo, client, args.scheduler, out / TUNE)
                results = tune_results(bench, read_rows(out / TUNE))
                write_tuned_gains(bench, results, out)
                _say_edges(bench, results)
                chunks = plan(bench, {key: r["point"] for key, r in results.items()})
            todo = _todo(chunks, done)
            print(
                f"ship-sim benchmark: {sum(len(c) for c in todo)} of {runs} runs in-process on Dask "
                f"({len(todo)} controller x task batches)"
                + (f"; {len(done)} rows kept" if args.resume else ""),
                file=sys.stderr,
                flush=True,
            )
            run_in_process(todo, client, args.scheduler, out)
        for name, program in programs:
            print(f"ship-sim benchmark: {program[-1]} over DDS", file=sys.stderr, flush=True)
            run_dds(bench, name, program, out, runs, done, write=True)
            runs += sum(
                len(seeds_of(bench, c))
                for _ in bench.tasks
                for c in bench.conditions
                if c not in bench.actuated
            )
        jobs = actuated_jobs(bench)
        if jobs:
            print(
                f"ship-sim benchmark: {len(jobs)} runs through the actuators over DDS",
                file=sys.stderr,
                flush=True,
            )
            _over_dds(bench, jobs, out, runs, done, write=True)
        rows = read_rows(out)
        write_rows(out, rows)
        (out / "table.md").write_text(table(rows), encoding="utf-8")
        figures(rows, bench, out)
    finally:
        claim.release()
    failed = sum(bool(r.get("score.failed")) or r.get("status") == "error" for r in rows)
    print(
        f"ship-sim benchmark: {len(rows)} runs, {failed} failed; {out / 'table.md'}, "
        f"{out / 'rows.parquet'}, figures in {out / 'figures'}; "
        f"{time.perf_counter() - start:.1f} s wall"
    )
    return 0
