"""The tables of docs/sensors.md ("The sensing sweep") from a sensing sweep's rows.

    .venv/bin/python scripts/sensing_table.py DIR [--metric cross_track_error.late_max_abs]

DIR: the --out of `ship-sim sweep sweeps/sensing.yaml` (or sensing_los_pid.yaml, sensing_period.yaml).
Printed, as markdown: one row per value of the first swept parameter that is not the control
period (the GNSS grade), one column per control period; a cell is the range of the metric over
everything else swept (IMU grade, latency, seeds) when no sample of it diverged, else how many
diverged and when.  Then, if the sweep has sensors.gnss.latency, the metric by latency at the
slowest control period where nothing diverged.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

from ship_sweep.execution import read_rows

PERIOD = "param.controller.control_period"
LATENCY = "param.sensors.gnss.latency"


def cell(rows: list[dict], metric: str) -> str:
    """The metric's range over rows that held, or how many diverged and when."""
    diverged = [r for r in rows if r["diverged"]]
    held = [r[metric] for r in rows if not r["diverged"]]
    if diverged and not held:
        at = [r["diverged_at_s"] for r in diverged]
        return f"diverged {len(diverged)}/{len(rows)} (t = {min(at):.1f}-{max(at):.1f} s)"
    text = f"{min(held):.2g}-{max(held):.2g} m"
    return text + (f", diverged {len(diverged)}/{len(rows)}" if diverged else "")


def period_table(rows: list[dict], by: str, metric: str) -> tuple[list[str], list[float]]:
    periods = sorted({r[PERIOD] for r in rows})
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        groups[(r[by], r[PERIOD])].append(r)
    values = list(dict.fromkeys(r[by] for r in rows))
    lines = [f"| {by.removeprefix('param.')} | " + " | ".join(f"{p:g} s" for p in periods) + " |"]
    lines.append("| --- |" + " --- |" * len(periods))
    for v in values:
        lines.append(f"| {v} | " + " | ".join(cell(groups[(v, p)], metric) for p in periods) + " |")
    held = [p for p in periods if not any(r["diverged"] for r in rows if r[PERIOD] == p)]
    return lines, held


def latency_table(rows: list[dict], period: float, metric: str) -> list[str]:
    latencies = sorted({r[LATENCY] for r in rows})
    keys = [k for k in ("param.sensors.gnss.preset", "param.sensors.imu.preset") if k in rows[0]]
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        if r[PERIOD] == period:
            groups[(tuple(r[k] for k in keys), r[LATENCY])].append(r)
    lines = [
        f"| {', '.join(k.removeprefix('param.') for k in keys)} | "
        + " | ".join(f"{lat} steps" for lat in latencies)
        + " |"
    ]
    lines.append("| --- |" + " --- |" * len(latencies))
    for combo in dict.fromkeys(c for c, _ in groups):
        maxima = [max(r[metric] for r in groups[(combo, lat)]) for lat in latencies]
        lines.append(f"| {', '.join(map(str, combo))} | " + " | ".join(f"{m:.3g} m" for m in maxima) + " |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--metric", default="cross_track_error.late_max_abs")
    args = parser.parse_args()
    rows = read_rows(args.out)
    metric = f"metric.{args.metric}"
    swept = [k for k in rows[0] if k.startswith("param.") and k != PERIOD]
    by = swept[0] if swept else PERIOD
    lines, held = period_table(rows, by, metric)
    print("\n".join(lines))
    if LATENCY in rows[0] and held:
        print(f"\nat {max(held):g} s, the maximum over the seeds:")
        print("\n".join(latency_table(rows, max(held), metric)))
    seeds = len({r["draw"] for r in rows})
    diverged = sum(r["diverged"] for r in rows)
    wall = sum(r["wall_s"] for r in rows)
    print(f"\n{len(rows)} samples, {seeds} seeds, {diverged} diverged; {wall:.0f} s of sample wall time")


if __name__ == "__main__":
    main()
