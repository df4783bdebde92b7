"""Baseline runs per wall second in the sweep engine: each law alone, and its seeds in one batch.

    .venv/bin/python bench/bench_baselines.py [--duration 20] [--seeds 10] [--laws los_pid,...] [--json FILE]

What `ship-sim benchmark` pays for a baseline's runs: the benchmark's own plan
(ship_sweep.benchmark.plan) of the river bend (`river_bend_nominal`) in the uncertain condition of
benchmarks/controllers.yaml (dM 20 %, dQ 30 %, wind, JONSWAP waves, current), --seeds disturbance
seeds, --duration simulated seconds each, for every law (and the Udwadia-Kalaba controller, for
scale). Per law, all measured in this one run:
- alone: ship_sweep.engine.run_sample of each seed one after another (build, simulate, scores);
- batch: ship_sweep.engine.run_batch of the seeds together (the benchmark's Dask task).
The machine may be shared: the best of --repeat runs is reported (default 2), and the ratio of
batch to alone says more than either.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

REPO = Path(__file__).resolve().parents[1]
LAWS = ("los_pid", "los_ismc", "backstepping", "udwadia_kalaba")


def bench_file(folder: Path, laws: list[str], seeds: int, duration: float) -> Path:
    conditions = (REPO / "benchmarks" / "controllers.yaml").read_text().split("conditions:\n", 1)[1]
    uncertain = "conditions:\n  uncertain:" + conditions.split("  uncertain:", 1)[1]
    path = folder / "bench.yaml"
    path.write_text(
        f"duration: {duration}\nseeds: {seeds}\nseed: 1\ncorridor: 5.0\n"
        f"controllers: [{', '.join(laws)}]\ntasks:\n  river_bend: {{scenario: river_bend_nominal}}\n"
        + uncertain
    )
    return path


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=20.0, help="simulated s per run")
    parser.add_argument("--seeds", type=int, default=10, help="runs per law (one batch)")
    parser.add_argument("--laws", default=",".join(LAWS))
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()

    from ship_sweep import benchmark
    from ship_sweep.engine import run_batch, run_sample

    laws = args.laws.split(",")
    with tempfile.TemporaryDirectory() as scratch:
        bench = benchmark.load_benchmark(bench_file(Path(scratch), laws, args.seeds, args.duration))
        chunks = {chunk[0]["labels"]["controller"]: chunk for chunk in benchmark.plan(bench)}
        results = {}
        for law in laws:
            chunk = chunks[law]
            run_sample(chunk[0])  # warm: kernels loaded, the curve's sympy compiled once per process
            rows = []
            alone = best(lambda c=chunk, out=rows: out.extend(run_sample(t) for t in c), args.repeat)
            batch_rows = []
            batch = best(lambda c=chunk, out=batch_rows: out.extend(run_batch(c)), args.repeat)
            bad = [r for r in rows + batch_rows if r["status"] != "ok"]
            assert not bad, [(r["controller"], r.get("reason")) for r in bad]
            n = len(chunk)
            results[law] = {
                "runs": n,
                "alone_s": alone,
                "batch_s": batch,
                "alone_runs_per_s": n / alone,
                "batch_runs_per_s": n / batch,
                "alone_ship_s_per_s": n * args.duration / alone,
                "batch_ship_s_per_s": n * args.duration / batch,
            }
    print(
        f"baseline runs in the sweep engine: river_bend uncertain, {args.seeds} seeds x "
        f"{args.duration:g} s (best of {args.repeat}); os.getloadavg() {os.getloadavg()[0]:.1f}"
    )
    print(
        "| controller | runs | alone (s) | batch (s) | alone runs/s | batch runs/s | batch ship-s/s "
        "| speed-up |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for law, r in results.items():
        print(
            f"| {law} | {r['runs']} | {r['alone_s']:.2f} | {r['batch_s']:.2f} | {r['alone_runs_per_s']:.3f} "
            f"| {r['batch_runs_per_s']:.3f} | {r['batch_ship_s_per_s']:.1f} "
            f"| {r['alone_s'] / r['batch_s']:.2f} |"
        )
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
