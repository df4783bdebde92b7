"""The tables of docs/sensors.md ("The sensing sweep") from a sensing sweep's rows.

    .venv/bin/python scripts/sensing_table.py DIR [--metric cross_track_error.late_max_abs]
        [--rows PARAM[,PARAM...]] [--columns PARAM]

DIR: the --out of `ship-sim sweep sweeps/sensing.yaml` (or sensing_los_pid.yaml, sensing_period.yaml,
sensing_imu_latency*.yaml, sensing_start*.yaml).
Printed, as markdown: one row per value of --rows (default: the first swept parameter that is not
the control period, the GNSS grade; several, comma-separated: one row per combination), one column
per value of --columns (default: the control period, else the last swept parameter); a cell is the
range of the metric over everything else swept (IMU grade, latency, seeds) when no sample of it
diverged, else how many diverged and when.  Then, if the columns are the control period and the sweep has
sensors.gnss.latency, the metric by latency at the slowest control period where nothing diverged.
Parameter names with or without their "param." prefix, e.g.
    --rows controller.compensation.enabled,sensors.imu.latency        (sensing_imu_latency.yaml)
    --rows sensors.imu.latency                                         (sensing_imu_latency_los_pid.yaml)
    --rows sensors.gnss.preset,estimator.initial_sigma.position --columns estimator.initial_error.position
                                                                       (sensing_start*.yaml)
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


def period_table(
    rows: list[dict], by: list[str], metric: str, across: str = PERIOD
) -> tuple[list[str], list]:
    """One row per combination of the by parameters, one column per value of across; and the
    values of across where no sample diverged."""
    columns = list(dict.fromkeys(r[across] for r in rows))
    if all(isinstance(c, (int, float)) for c in columns):
        columns.sort()
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        groups[(tuple(r[b] for b in by), r[across])].append(r)
    values = list(dict.fromkeys(tuple(r[b] for b in by) for r in rows))
    unit = " s" if across == PERIOD else ""
    head = ", ".join(b.removeprefix("param.") for b in by)
    if across != PERIOD:
        head += f" \\ {across.removeprefix('param.')}"
    names = [f"{c:g}{unit}" if isinstance(c, float) else str(c) for c in columns]
    lines = [f"| {head} | " + " | ".join(names) + " |"]
    lines.append("| --- |" + " --- |" * len(columns))
    for v in values:
        cells = " | ".join(cell(groups[(v, c)], metric) for c in columns)
        lines.append(f"| {', '.join(map(str, v))} | " + cells + " |")
    held = [c for c in columns if not any(r["diverged"] for r in rows if r[across] == c)]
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
    parser.add_argument("--rows", help="the row parameter(s), comma-separated (default: the first swept)")
    parser.add_argument(
        "--columns", default=PERIOD, help="the column parameter (default: the control period)"
    )
    args = parser.parse_args()
    rows = read_rows(args.out)
    metric = f"metric.{args.metric}"
    param = lambda name: name if name.startswith("param.") else f"param.{name}"  # noqa: E731
    across = param(args.columns)
    swept = [k for k in rows[0] if k.startswith("param.")]
    if across not in rows[0]:  # e.g. the period, in a sweep that runs at its base's
        across = swept[-1]
    if args.rows:
        by = [param(b) for b in args.rows.split(",")]
    else:
        by = [k for k in swept if k != across][:1] or [across]
    lines, held = period_table(rows, by, metric, across)
    print("\n".join(lines))
    if across == PERIOD and LATENCY in rows[0] and held:
        print(f"\nat {max(held):g} s, the maximum over the seeds:")
        print("\n".join(latency_table(rows, max(held), metric)))
    seeds = len({r["draw"] for r in rows})
    diverged = sum(r["diverged"] for r in rows)
    wall = sum(r["wall_s"] for r in rows)
    print(f"\n{len(rows)} samples, {seeds} seeds, {diverged} diverged; {wall:.0f} s of sample wall time")


if __name__ == "__main__":
    main()
