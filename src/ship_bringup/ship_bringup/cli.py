"""ship-sim: run scenarios over DDS, analyse and compare their bags.

  ship-sim run SCENARIO [--duration S] [--out DIR] [--realtime] [--domain-id N] [--no-analyze]
  ship-sim analyze BAG [--out DIR]
  ship-sim compare BAG [BAG ...] --out DIR [--labels A B ...]
  ship-sim list
SCENARIO is a params file or the name of a packaged one (ship-sim list).
"""

from __future__ import annotations

import argparse
import sys
from datetime import datetime
from pathlib import Path

from .scenario import ScenarioError, load_scenario, packaged_scenarios


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="ship-sim", description="ship SIL simulation over ROS 2")
    sub = parser.add_subparsers(dest="command", required=True)
    run_p = sub.add_parser("run", help="run a scenario (a file, or a packaged scenario's name)")
    run_p.add_argument("scenario")
    run_p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    run_p.add_argument("--out", type=Path, help="output folder (default: runs/<scenario>-<time>)")
    run_p.add_argument("--realtime", action="store_true", help="step on the wall clock instead of lockstep")
    run_p.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: a free one)")
    run_p.add_argument("--wall-timeout", type=float, default=600.0, help="abort after this many wall seconds")
    run_p.add_argument("--no-analyze", action="store_true", help="skip figures and metrics")
    analyze_p = sub.add_parser("analyze", help="figures and metrics.json of one bag")
    analyze_p.add_argument("bag", type=Path)
    analyze_p.add_argument("--out", type=Path, help="default: the bag's parent folder")
    compare_p = sub.add_parser("compare", help="overlay several runs in one set of figures")
    compare_p.add_argument("bags", type=Path, nargs="+")
    compare_p.add_argument("--out", type=Path, required=True)
    compare_p.add_argument("--labels", nargs="+", help="one label per bag (default: the run folder names)")
    sub.add_parser("list", help="the packaged scenarios")
    args = parser.parse_args(argv)

    if args.command == "list":
        for name, path in sorted(packaged_scenarios().items()):
            print(f"{name:32s} {path}")
        return 0
    if args.command == "run":
        return _run(args)
    if args.command == "analyze":
        return _analyze(args.bag, args.out or args.bag.parent)
    labels = args.labels or [None] * len(args.bags)
    if len(labels) != len(args.bags):
        print("ship-sim compare: give one label per bag", file=sys.stderr)
        return 2
    from .analysis import plot_runs, read_bag

    runs = [read_bag(bag, label) for bag, label in zip(args.bags, labels, strict=True)]
    for path in plot_runs(runs, args.out):
        print(path)
    return 0


def _run(args) -> int:
    from .runner import run

    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        print(f"ship-sim: {exc}", file=sys.stderr)
        return 2
    out = args.out or Path("runs") / f"{scenario.name}-{datetime.now():%Y%m%d-%H%M%S}"
    try:
        result = run(
            scenario,
            out,
            args.duration,
            args.domain_id,
            args.realtime,
            args.wall_timeout,
            progress=sys.stderr.isatty(),
        )
    except ScenarioError as exc:  # found by the check before any node started
        print(f"ship-sim: {exc}", file=sys.stderr)
        return 2
    print(f"ship-sim: {scenario.name} on ROS_DOMAIN_ID {result.domain_id}, {result.wall_time:.1f} s wall")
    if result.real_time_factor is not None:
        print(f"ship-sim: real-time factor {result.real_time_factor:.1f}")
    for name, why in result.failures.items():
        print(f"ship-sim: node '{name}' failed: {why}", file=sys.stderr)
    bag = out / "bag"
    if bag.exists() and not args.no_analyze:
        _analyze(bag, out)
    print(f"ship-sim: logs in {out / 'logs'}")
    return 0 if result.ok else 1


def _analyze(bag: Path, out: Path) -> int:
    from .analysis import metrics, plot_runs, read_bag, write_metrics

    try:
        run = read_bag(bag)
    except (ValueError, FileNotFoundError) as exc:
        print(f"ship-sim analyze: {exc}", file=sys.stderr)
        return 2
    figures = plot_runs([run], out / "figures")
    path = write_metrics(run, out)
    summary = metrics(run)
    for key, value in summary.items():
        if key.endswith("_error"):
            print(
                f"  {key:24s} final {value['final']:+.3e}  RMS {value['rms']:.3e}  "
                f"late max {value['late_max_abs']:.3e}  settling {value['settling_time_s']} s"
            )
        elif key.endswith("_norm"):
            name = f"|{key[: -len('_norm')]}|"
            print(f"  {name:30s} peak {value['peak']:.4g}  RMS {value['rms']:.4g}")
    print(f"ship-sim: bag {bag}")
    print(f"ship-sim: metrics {path}; {len(figures)} figures in {out / 'figures'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
