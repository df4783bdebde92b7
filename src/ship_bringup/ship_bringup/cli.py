"""ship-sim: run scenarios over DDS, analyse and compare their bags.

ship-sim run SCENARIO [--duration S] [--out DIR] [--realtime] [--domain-id N]
"""

from __future__ import annotations

import argparse
import sys
from datetime import datetime
from pathlib import Path

from .runner import run
from .scenario import ScenarioError, load_scenario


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
    args = parser.parse_args(argv)

    if args.command == "run":
        try:
            scenario = load_scenario(args.scenario)
        except ScenarioError as exc:
            print(f"ship-sim: {exc}", file=sys.stderr)
            return 2
        out = args.out or Path("runs") / f"{scenario.name}-{datetime.now():%Y%m%d-%H%M%S}"
        result = run(scenario, out, args.duration, args.domain_id, args.realtime, args.wall_timeout)
        print(f"ship-sim: {scenario.name} on ROS_DOMAIN_ID {result.domain_id}, {result.wall_time:.1f} s wall")
        print(f"ship-sim: logs in {out / 'logs'}")
        for name, why in result.failures.items():
            print(f"ship-sim: node '{name}' failed: {why}", file=sys.stderr)
        return 0 if result.ok else 1
    return 2


if __name__ == "__main__":
    sys.exit(main())
