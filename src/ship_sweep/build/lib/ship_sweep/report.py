"""summary.json and the figures of a sweep, from its Parquet rows.

- figures/cdf.png: empirical CDF of the late (last quarter) path and roll errors, the pass threshold;
- figures/metrics_vs_parameters.png: the key metrics against each swept parameter, and (with
  every_metric, `ship-sim sweep --all-figures`) figures/metric-<name>.png for every other metric:
  19 more figures, about 3/4 of the report's time (drawing a figure costs 0.3-0.5 s);
- figures/pass_fraction.png: the pass fraction in bins of each swept parameter;
- figures/eq40_margin.png: the late path error against the eq. 40 gain-condition margin
  1 - n sigma dM / (1 + dM) - alpha0 at each sample's actual dM.
summary.json: counts (ok, diverged, error), the pass criterion and fraction, quantiles of
every metric, the worst samples with their parameters, where the threshold holds along
the eq. 40 margin, the wall time.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

LATE_ERRORS = (  # (column, label) of the CDF; the first present of each pair
    ("metric.path_error.late_max_abs", "late |path error| (m)"),
    ("metric.cross_track_error.late_max_abs", "late |cross-track error| (m)"),
    ("metric.roll_error.late_max_abs", "late |roll error| (rad)"),
)
KEY_METRICS = (
    "metric.path_error.late_max_abs",
    "metric.roll_error.late_max_abs",
    "metric.path_error.rms",
    "metric.control/uncertainty_wrench_norm.peak",
    "metric.control/wrench_norm.rms",
)
WORST = 10


def _column(rows: list[dict], key: str) -> np.ndarray:
    return np.array([np.nan if r.get(key) is None else float(r[key]) for r in rows], dtype=float)


def passed(rows: list[dict], metric: str | None, limit: float | None) -> np.ndarray:
    ok = np.array([r["status"] == "ok" for r in rows], dtype=bool)
    if metric is None:
        return ok
    values = _column(rows, f"metric.{metric}" if not metric.startswith("metric.") else metric)
    with np.errstate(invalid="ignore"):
        return ok & (values <= limit)


def summarize(sweep, rows: list[dict], plan: list[dict], wall_s: float | None) -> dict:
    metric = sweep.pass_metric
    good = passed(rows, metric, sweep.pass_max)
    status = [r["status"] for r in rows]
    out: dict = {
        "sweep": str(sweep.path),
        "base": sweep.base.name,
        "samples": len(plan),
        "rows": len(rows),
        "complete": len(rows) == len(plan),
        "ok": status.count("ok"),
        "diverged": status.count("diverged"),
        "error": status.count("error"),
        "pass": {"metric": metric, "max": sweep.pass_max, "count": int(good.sum())},
        "pass_fraction": float(good.mean()) if rows else None,
        "parameters": [d.parameter for d in sweep.parameters],
        "wall_s": wall_s,
    }
    if rows:
        sim = np.nansum(_column(rows, "steps"))
        out["sample_wall_s_sum"] = float(np.nansum(_column(rows, "wall_s")))
        out["steps_sum"] = float(sim)
    quantiles = {}
    for key in sorted({k for r in rows for k in r if k.startswith("metric.")}):
        v = _column(rows, key)
        v = v[np.isfinite(v)]
        if len(v):
            q = np.quantile(v, [0.0, 0.5, 0.9, 0.99, 1.0])
            quantiles[key[len("metric.") :]] = dict(
                zip(("min", "p50", "p90", "p99", "max"), map(float, q), strict=True)
            )
    out["quantiles"] = quantiles
    order_key = f"metric.{metric}" if metric else KEY_METRICS[0]
    values = _column(rows, order_key)
    bad_first = np.where(np.array(status) != "ok", np.inf, np.nan_to_num(values, nan=np.inf))
    worst = []
    for i in np.argsort(-bad_first, kind="stable")[:WORST]:
        r = rows[int(i)]
        worst.append(
            {
                "index": r["index"],
                "status": r["status"],
                "reason": r.get("reason") or "",
                order_key[len("metric.") :]: None if not math.isfinite(values[i]) else float(values[i]),
                "parameters": {k[len("param.") :]: r[k] for k in r if k.startswith("param.")},
            }
        )
    out["worst"] = worst
    margin = _column(rows, "eq40_margin")
    if rows and np.any(np.isfinite(margin)):
        fine = np.isfinite(margin)
        held, broke = fine & good, fine & ~good
        out["eq40"] = {
            "margin_range": [float(np.min(margin[fine])), float(np.max(margin[fine]))],
            "passing_at_margin_min": float(np.min(margin[held])) if held.any() else None,
            "failing_at_margin_max": float(np.max(margin[broke])) if broke.any() else None,
            "pass_fraction_margin_ge_0": float(good[fine & (margin >= 0)].mean())
            if (fine & (margin >= 0)).any()
            else None,
            "pass_fraction_margin_lt_0": float(good[fine & (margin < 0)].mean())
            if (fine & (margin < 0)).any()
            else None,
        }
        for d in sweep.parameters:
            key = f"param.{d.parameter}"
            if d.continuous and key in rows[0]:
                v = _column(rows, key)
                out["eq40"].setdefault("pass_fraction_by", {})[d.parameter] = _binned(v, good, d.low, d.high)
    return out


def _binned(values: np.ndarray, good: np.ndarray, low: float, high: float, bins: int = 5) -> list[dict]:
    edges = np.linspace(low, high, bins + 1)
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        inside = (values >= a) & ((values < b) if b < high else (values <= b))
        out.append(
            {
                "from": float(a),
                "to": float(b),
                "n": int(inside.sum()),
                "pass_fraction": float(good[inside].mean()) if inside.any() else None,
            }
        )
    return out


def plot(sweep, rows: list[dict], out_dir: Path, every_metric: bool = False) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ship_analysis.analysis import save_figure

    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    good = passed(rows, sweep.pass_metric, sweep.pass_max)

    def save(fig, name: str) -> None:
        written.append(save_figure(fig, out_dir / name))

    present = [(k, label) for k, label in LATE_ERRORS if any(r.get(k) is not None for r in rows)]
    if present:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for key, label in present:
            v = np.sort(_column(rows, key))
            v = v[np.isfinite(v)]
            if len(v):
                ax.step(
                    v, np.arange(1, len(v) + 1) / len(rows), where="post", label=f"{label}, {len(v)} samples"
                )
        if sweep.pass_metric and sweep.pass_max is not None:
            ax.axvline(
                sweep.pass_max,
                color="k",
                ls="--",
                lw=1,
                label=f"pass: {sweep.pass_metric} ≤ {sweep.pass_max:g}",
            )
        n_bad = sum(r["status"] != "ok" for r in rows)
        ax.set(
            xscale="log",
            xlabel="late max |error| (last quarter of the run)",
            ylabel="fraction of samples",
            title=f"{sweep.base.name}: {len(rows)} samples ({n_bad} diverged or failed), "
            f"pass {good.mean():.1%}",
        )
        ax.grid(True, which="both", alpha=0.3)
        ax.title.set_fontsize(9)
        ax.legend(fontsize=8, loc="upper left")
        save(fig, "cdf.png")

    params = [d for d in sweep.parameters if f"param.{d.parameter}" in rows[0]]
    metric_keys = sorted({k for r in rows for k in r if k.startswith("metric.")})
    key_metrics = [k for k in KEY_METRICS if k in metric_keys]

    def scatter_row(axes, key: str) -> None:
        y = _column(rows, key)
        for ax, d in zip(axes, params, strict=True):
            x = np.array([r[f"param.{d.parameter}"] for r in rows])
            if x.dtype.kind not in "fiub":
                labels = sorted(set(x.tolist()), key=str)
                x = np.array([labels.index(v) for v in x.tolist()], dtype=float)
                ax.set_xticks(range(len(labels)), [str(v) for v in labels])
            ax.scatter(x[good], y[good], s=6, c="tab:blue", label="pass")
            ax.scatter(x[~good], y[~good], s=6, c="tab:red", label="fail")
            positive = y[np.isfinite(y)]
            if len(positive) and np.all(positive > 0) and positive.max() / positive.min() > 100:
                ax.set_yscale("log")
            ax.set_xlabel(d.parameter, fontsize=7)
            ax.tick_params(labelsize=7)
        axes[0].set_ylabel(key[len("metric.") :], fontsize=7)

    if params and key_metrics:
        fig, axes = plt.subplots(
            len(key_metrics), len(params), figsize=(2.6 * len(params), 2.2 * len(key_metrics)), squeeze=False
        )
        for i, key in enumerate(key_metrics):
            scatter_row(axes[i], key)
        axes[0, 0].legend(fontsize=7)
        save(fig, "metrics_vs_parameters.png")
        for key in metric_keys if every_metric else ():
            if key in key_metrics:
                continue
            fig, axes = plt.subplots(1, len(params), figsize=(2.6 * len(params), 2.4), squeeze=False)
            scatter_row(axes[0], key)
            name = key[len("metric.") :].replace("/", "_")
            save(fig, f"metric-{name}.png")

        fig, axes = plt.subplots(1, len(params), figsize=(2.6 * len(params), 2.6), squeeze=False)
        for ax, d in zip(axes[0], params, strict=True):
            x = [r[f"param.{d.parameter}"] for r in rows]
            if d.continuous:
                bins = _binned(np.array(x, float), good, d.low, d.high, 8)
                ax.bar(
                    [0.5 * (b["from"] + b["to"]) for b in bins],
                    [b["pass_fraction"] or 0 for b in bins],
                    width=(d.high - d.low) / 8 * 0.9,
                )
            else:
                labels = sorted(set(x), key=str)
                ax.bar(range(len(labels)), [good[[v == label for v in x]].mean() for label in labels])
                ax.set_xticks(range(len(labels)), [str(v) for v in labels])
            ax.set(ylim=(0, 1.05), xlabel=d.parameter)
            ax.xaxis.label.set_fontsize(7)
            ax.tick_params(labelsize=7)
        axes[0, 0].set_ylabel("pass fraction")
        save(fig, "pass_fraction.png")

    margin = _column(rows, "eq40_margin")
    late = _column(rows, key_metrics[0]) if key_metrics else None
    if late is not None and np.any(np.isfinite(margin)):
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        ax.scatter(margin[good], late[good], s=6, c="tab:blue", label="pass")
        ax.scatter(margin[~good], late[~good], s=6, c="tab:red", label="fail (or diverged)")
        ax.axvline(0.0, color="k", lw=1, ls=":", label="eq. 40 margin = 0")
        if sweep.pass_max is not None:
            ax.axhline(sweep.pass_max, color="k", lw=1, ls="--", label=f"threshold {sweep.pass_max:g}")
        ax.set(
            yscale="log",
            xlabel="eq. 40 margin 1 - n σ δM/(1+δM) - α0 at the sample's δM",
            ylabel=key_metrics[0][len("metric.") :],
            title="Compensation against the sufficient gain condition",
        )
        ax.legend(fontsize=8)
        save(fig, "eq40_margin.png")
    return written


def write_report(
    sweep,
    out: Path,
    plan: list[dict],
    rows: list[dict],
    wall_s: float | None = None,
    every_metric: bool = False,
) -> dict:
    """summary.json and the figures of rows (execution.read_rows(out)) in out (every_metric: also
    one figure per metric beyond the key ones)."""
    summary = summarize(sweep, rows, plan, wall_s)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=_plain) + "\n")
    if rows:
        summary["figures"] = [str(p) for p in plot(sweep, rows, out / "figures", every_metric)]
    return summary


def _plain(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.bool_):
        return bool(value)
    raise TypeError(type(value).__name__)
