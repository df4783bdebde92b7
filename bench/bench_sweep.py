"""Simulated ship-seconds per wall second: DDS graph, in-process loop, batch, sweep end to end.

    .venv/bin/python bench/bench_sweep.py [--quick] [--json FILE]

All measured in this one run, on this machine (which others may share: compare the ratios):
- the DDS graph: `ship-sim run`'s runner.run of the scenario (start-up, lockstep, shut-down and
  the bag included), GRAPH_S simulated seconds;
- the single in-process loop (ship_sweep.engine.simulate: the nodes' objects, the plant's lockstep)
  of one ship, building the nodes excluded and included;
- the batch (ship_sweep.engine.simulate_batch) at N = 1, 10, 100, 1,000 ships per step;
- the sweep end to end: run_sweep on an embedded LocalCluster of 2 processes (Dask's start,
  the per-sample node builds, Parquet, summary and figures included), one sample per task,
  and with --chunk 10 --batch; and a study-sized one, 200 samples of 60 s (the shipped
  study's duration) with --chunk 25 --batch and with the default of `ship-sim sweep` (batch,
  two tasks per worker: --chunk 50 here), where Dask's start and the figures (about 5 s
  together here, whatever the sweep's size) weigh less.
Each for the nominal scenario (paper_nominal) and the compensated one (paper_uncertain_compensated).
The graph, the loop and the batches up to N = 100 are the best of --repeat runs (default 3):
the machine is shared, and a run slowed by other work says nothing of the code.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

SCENARIOS = ("paper_nominal", "paper_uncertain_compensated")


def sweep_text(base: str, samples: int, duration: float) -> str:
    parameters = (
        "  plant.mass_uncertainty: {uniform: [0.0, 0.5]}\n  plant.force_uncertainty: {uniform: [0.0, 0.6]}\n"
    )
    if base == "paper_uncertain_compensated":
        parameters += (
            "  disturbance.wind.speed: {uniform: [0.0, 15.0]}\n  plant.current_speed: {uniform: [0.0, 1.0]}\n"
        )
    return f"base: {base}\nsamples: {samples}\nseed: 1\nduration: {duration}\nparameters:\n{parameters}"


def tasks(base: str, samples: int, duration: float, folder: Path) -> list[dict]:
    from ship_sweep.design import design, load_sweep
    from ship_sweep.execution import tasks_of

    path = folder / f"{base}-{samples}.yaml"
    path.write_text(sweep_text(base, samples, duration))
    sweep = load_sweep(path)
    return tasks_of(sweep.text, sweep.base.path.read_text(), sweep.base.nodes, design(sweep), duration)


def graph(base: str, duration: float, folder: Path) -> dict:
    from ship_bringup.runner import run
    from ship_bringup.scenario import load_scenario

    out = folder / f"graph-{base}-{len(list(folder.glob(f'graph-{base}-*')))}"  # a new folder per run
    result = run(load_scenario(base), out, duration)
    assert result.ok, result.failures
    return {
        "ship_s_per_s": duration / result.wall_time,
        "wall_s": result.wall_time,
        "rtf": result.real_time_factor,
    }


def single(base: str, duration: float, folder: Path) -> dict:
    from ship_sweep.engine import build_task, simulate

    task = tasks(base, 1, duration, folder)[0]
    simulate(build_task(task))  # warm: kernels loaded, sympy's constraints compiled once
    start = time.perf_counter()
    objects = build_task(task)
    built = time.perf_counter()
    simulate(objects)
    end = time.perf_counter()
    return {
        "ship_s_per_s": duration / (end - built),
        "with_build_ship_s_per_s": duration / (end - start),
        "build_s": built - start,
    }


def batch(base: str, n: int, duration: float, folder: Path) -> dict:
    from ship_sweep.engine import build_task, simulate_batch

    warm = tasks(base, 2, 0.1, folder)
    simulate_batch([build_task(t) for t in warm])  # kernels compiled or loaded before the clock starts
    objects = [build_task(t) for t in tasks(base, n, duration, folder)]
    start = time.perf_counter()
    simulate_batch(objects)
    wall = time.perf_counter() - start
    return {"ship_s_per_s": n * duration / wall, "wall_s": wall}


def sweep(
    base: str, samples: int, duration: float, folder: Path, chunk: int | None = 1, as_batch: bool = False
) -> dict:
    """run_sweep end to end; chunk None, as_batch True: the default of `ship-sim sweep`."""
    from ship_sweep.execution import run_sweep

    path = folder / f"sweep-{base}-{samples}.yaml"
    path.write_text(sweep_text(base, samples, duration))
    out = folder / f"sweep-{base}-{samples}-{chunk}-{as_batch}"
    start = time.perf_counter()
    summary = run_sweep(path, out, workers=2, chunk=chunk, batch=as_batch, progress=False)
    wall = time.perf_counter() - start
    assert summary["complete"]
    return {"ship_s_per_s": samples * duration / wall, "wall_s": wall, "samples": samples}


def best(repeat: int, measure, *args, **kwargs) -> dict:
    """The run of `measure` with the most ship-seconds per wall second, of `repeat`."""
    runs = [measure(*args, **kwargs) for _ in range(max(1, repeat))]
    return max(runs, key=lambda r: r["ship_s_per_s"]) | {"runs": len(runs)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs (a smoke test of the bench)")
    parser.add_argument("--json", type=Path, help="write the figures here too")
    parser.add_argument(
        "--repeat", type=int, default=3, help="best of this many runs (graph, loop, batch <= 100)"
    )
    args = parser.parse_args()
    q = args.quick
    graph_s, single_s, sweep_n, sweep_s = (5.0, 5.0, 8, 5.0) if q else (20.0, 20.0, 40, 20.0)
    study_n, study_s = (20, 5.0) if q else (200, 60.0)
    sizes = (1, 10) if q else (1, 10, 100, 1000)
    results: dict = {}
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as scratch:
        folder = Path(scratch)
        for base in SCENARIOS:
            r = results[base] = {}
            r["graph"] = best(args.repeat, graph, base, graph_s, folder)
            r["single"] = best(args.repeat, single, base, single_s, folder)
            for n in sizes:
                duration = max(1.0, single_s * 10 / n / 4) if n > 1 else single_s
                r[f"batch_{n}"] = best(args.repeat if n <= 100 else 1, batch, base, n, duration, folder)
            r["sweep"] = sweep(base, sweep_n, sweep_s, folder)
            r["sweep_batch10"] = sweep(base, sweep_n, sweep_s, folder, chunk=10, as_batch=True)
            r["study_batch25"] = sweep(base, study_n, study_s, folder, chunk=25, as_batch=True)
            r["study_default"] = sweep(base, study_n, study_s, folder, chunk=None, as_batch=True)
    print("| ship-seconds per wall second | " + " | ".join(SCENARIOS) + " |")
    print("| --- | " + " | ".join("---" for _ in SCENARIOS) + " |")
    rows = (
        ["graph", "single"]
        + [f"batch_{n}" for n in sizes]
        + ["sweep", "sweep_batch10", "study_batch25", "study_default"]
    )
    labels = {
        "graph": f"DDS graph (runner.run, {graph_s:g} s, start-up and shut-down included)",
        "single": "in-process loop, one ship (build excluded)",
        "sweep": f"sweep end to end, LocalCluster 2 workers, {sweep_n} x {sweep_s:g} s, 1 sample/task",
        "sweep_batch10": f"the same, --chunk 10 --batch, {sweep_n} x {sweep_s:g} s",
        "study_batch25": f"the same, --chunk 25 --batch, {study_n} x {study_s:g} s",
        "study_default": f"the same, the default (batch, two tasks per worker), {study_n} x {study_s:g} s",
    } | {f"batch_{n}": f"batch, N = {n} (one process)" for n in sizes}
    for row in rows:
        cells = []
        for base in SCENARIOS:
            value = results[base][row]["ship_s_per_s"]
            ratio = value / results[base]["graph"]["ship_s_per_s"]
            cells.append(f"{value:,.1f} ({ratio:,.0f} x graph)")
        print(f"| {labels[row]} | " + " | ".join(cells) + " |")
    for base in SCENARIOS:
        s = results[base]["single"]
        print(
            f"{base}: building the three nodes in-process {s['build_s'] * 1e3:.0f} ms per sample; "
            f"graph real-time factor while stepping {results[base]['graph']['rtf']}"
        )
    if args.json:
        args.json.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
