"""Allocation solvers side by side on the catamaran's problem, measured in this one run.

    .venv/bin/python bench/bench_allocation.py [--samples 300] [--repeats 5]

The problem: tau = B f for the shipped actuator set (ship_plant catamaran_actuators.yaml) at
u = 1.5 m/s, B (6 x 7), min |B f - tau|^2 + eps |f|^2 within the bounds (allocation.allocate's
problem, eps relative 1e-8, normalised as allocate does).  Demands: "feasible", tau = B f
with f drawn inside the box; "infeasible", tau drawn with each component up to 3x what the
set reaches (most out of reach).  Per solver: median microseconds per call (the median of
`repeats` interleaved timings of a loop over all samples; the machine is shared), the worst
bound violation of its raw output (allocate clips it), and its objective against the best
any solver found on the same sample (relative excess: median and worst).  pinv_clip is
Fossen's pseudo-inverse plus clipping, the reference.  "allocate(<solver>)" is the whole
call: normalisation, the solver, the polish (the eps -> 0 limit: exact demands met to
rounding, so its eps-objective is a little above the QP's while its residual is ~ 0), the
result.  Solvers that are not installed are left out."""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import time

import numpy as np

from ship_controller import allocation as al
from ship_plant.actuators import load_actuator_set

RHO = 1000.0


def problems(samples: int, seed: int = 1):
    actuators = load_actuator_set()
    nu = np.array([1.5, 0, 0, 0, 0, 0.0])
    B, lo, hi = actuators.force_matrix(nu, RHO)
    rng = np.random.default_rng(seed)
    reach = np.abs(B) @ np.maximum(np.abs(lo), np.abs(hi))
    feasible = [B @ rng.uniform(lo, hi) for _ in range(samples)]
    infeasible = [rng.uniform(-3, 3, 6) * reach for _ in range(samples)]
    return B, lo, hi, {"feasible": feasible, "infeasible": infeasible}


def raw_solvers(B: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """name -> tau -> f: each solver alone on allocate's normalised problem (W = H = I here),
    then allocate itself with each solver (normalisation, solve, polish, result)."""
    eps = al.regularisation_weight(B)
    size = np.maximum(np.abs(lo), np.abs(hi))
    Bn = B * size
    c = np.linalg.norm(Bn)
    Bn, reg = Bn / c, eps * size**2 / c**2
    out = {"pinv_clip": lambda tau: np.clip(np.linalg.pinv(B) @ tau, lo, hi)}
    names = [n for n in al.SOLVERS if n in ("bvls", "trf") or importlib.util.find_spec(n) is not None]
    for name in names:

        def alone(tau, solve=al._SOLVE[name]):
            g = solve(Bn, tau / c, reg, lo / size, hi / size)
            return None if g is None else g * size

        out[name] = alone
    for name in names:
        out[f"allocate({name})"] = lambda tau, name=name: al.allocate(B, tau, lo, hi, solver=name).f
    return out, eps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    B, lo, hi, sets = problems(args.samples)
    solvers, eps = raw_solvers(B, lo, hi)
    print(f"B {B.shape}, eps = {eps:.3g}, {args.samples} samples per set, auto = {al._installed_auto()}")
    for set_name, taus in sets.items():
        raw = {name: [fn(t) for t in taus] for name, fn in solvers.items()}
        failed = {name: sum(f is None for f in fs) for name, fs in raw.items()}
        # a failure (None: the solver gave up) counts as f = 0 in the figures below
        results = {
            name: [np.zeros(B.shape[1]) if f is None else np.asarray(f, dtype=float) for f in fs]
            for name, fs in raw.items()
        }
        timings: dict[str, list[float]] = {name: [] for name in solvers}
        for _ in range(args.repeats):  # interleaved: each repeat times every solver once
            for name, fn in solvers.items():
                t0 = time.perf_counter()
                for t in taus:
                    fn(t)
                timings[name].append((time.perf_counter() - t0) / len(taus) * 1e6)

        def objective(f: np.ndarray, tau: np.ndarray) -> float:
            return float(np.sum((B @ f - tau) ** 2) + eps * np.sum(f**2))

        best = [
            min(objective(np.clip(results[n][i], lo, hi), t) for n in solvers if raw[n][i] is not None)
            for i, t in enumerate(taus)
        ]
        print(f"\n{set_name} demands")
        print(
            "| solver | µs per call | failed | worst bound violation (N) "
            "| objective excess median / worst | residual median (N, N m) |"
        )
        print("| --- | ---: | ---: | ---: | ---: | ---: |")
        for name in solvers:
            fs = results[name]
            violation = max(float(np.max(np.maximum(lo - f, 0) + np.maximum(f - hi, 0))) for f in fs)
            excess = [
                (objective(np.clip(f, lo, hi), t) - b) / max(b, 1.0)
                for f, t, b in zip(fs, taus, best, strict=True)
            ]
            resid = statistics.median(
                float(np.linalg.norm(B @ np.clip(f, lo, hi) - t)) for f, t in zip(fs, taus, strict=True)
            )
            print(
                f"| {name} | {statistics.median(timings[name]):.1f} | {failed[name]} | {violation:.2g} | "
                f"{statistics.median(excess):.2g} / {max(excess):.2g} | {resid:.4g} |"
            )


if __name__ == "__main__":
    main()
