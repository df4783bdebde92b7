"""The compiled kernels beside the numpy formulas they replaced, measured in this one run.

    .venv/bin/python bench/bench_kernels.py            # the table, then the compile/cache times
    .venv/bin/python bench/bench_kernels.py --first-call   # (internal) import + first call of each
    .venv/bin/python bench/bench_kernels.py --first-call-numpy   # (internal) the same, numpy baseline

Each figure is the median of REPEATS timings of a loop of calls, numpy
(bench/from_history.py: the old code, one ship a call) and compiled side by side,
interleaved: the machine is shared.
Compiled: through the one-ship wrapper the nodes call (N = 1), and the batch kernel at
N = 1,000 ships per call, given per ship.  Ratio = numpy / compiled.  Then the start-up:
import and first call of every kernel in fresh processes, with an empty numba cache
(NUMBA_CACHE_DIR, a temporary folder: everything compiles) and twice more loading it,
beside the numpy baseline.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from from_history import baseline  # noqa: E402

REPEATS = 7
N_BATCH = 1000
STATE = ([3.095, 9.0, 0.1, 0.05, 0.02, 0.3], [1.0, 0.2, 0.05, 0.01, 0.01, 0.02])
TAU = np.array([2e4, 1e3, 0, 0, 0, 1e3])
CURRENT = np.array([0.3, 0.2, 0.0])


def per_call_us(fn, number: int) -> float:
    start = time.perf_counter()
    for _ in range(number):
        fn()
    return (time.perf_counter() - start) / number * 1e6


def median_us(candidates: dict[str, tuple], repeats: int = REPEATS) -> dict[str, float]:
    """{name: median µs per call (or per ship)}, the candidates timed in turn, `repeats` rounds."""
    samples: dict[str, list[float]] = {name: [] for name in candidates}
    for fn, _number, _per in candidates.values():
        fn()  # warm up (and compile, if the cache is cold)
    for _ in range(repeats):
        for name, (fn, number, per) in candidates.items():
            samples[name].append(per_call_us(fn, number) / per)
    return {name: statistics.median(s) for name, s in samples.items()}


def kernel_rows() -> list[tuple[str, float, float, float]]:
    """[(kernel, numpy µs, compiled µs at N = 1, compiled µs per ship at N = 1,000)]."""
    old = baseline("baseline_numpy")

    from ship_disturbance.morison import HullStrips, batch_morison_load, morison_load
    from ship_disturbance.waves import WaveField
    from ship_disturbance.wind import Windage, batch_wind_load, wind_load
    from ship_plant.dynamics import ShipModel, batch_model_forces, batch_state_derivative, make_state
    from ship_plant.integration import batch_rk4_step, rk4_step
    from ship_plant.kinematics import quaternion_to_rotation
    from ship_plant.vessel import load_vessel

    vessel = load_vessel()
    new_model, old_model = ShipModel(vessel, current_ned=CURRENT), old.ShipModel(vessel, current_ned=CURRENT)
    x = make_state(*STATE)
    R = quaternion_to_rotation(x[3:7])
    rng = np.random.default_rng(0)
    xs = np.array(
        [
            make_state(
                np.array(STATE[0]) + rng.normal(0, 0.05, 6), np.array(STATE[1]) + rng.normal(0, 0.2, 6)
            )
            for _ in range(N_BATCH)
        ]
    )
    taus = np.tile(TAU, (N_BATCH, 1))
    Rs = quaternion_to_rotation(xs[:, 3:7])
    sea_args = (0.5, 3.0, 3.3, 90.0, 10.0, 100, 5)
    new_sea, old_sea = WaveField.jonswap_sea(*sea_args), old.WaveField.jonswap_sea(*sea_args)
    new_strips, old_strips = HullStrips.from_vessel(vessel), old.HullStrips.from_vessel(vessel)
    new_windage, old_windage = Windage.from_vessel(vessel), old.Windage.from_vessel(vessel)
    psi, speeds, directions = np.full(N_BATCH, 0.3), np.full(N_BATCH, 8.0), np.full(N_BATCH, 90.0)
    nus = np.ascontiguousarray(xs[:, 7:])
    # a demi-hull crossing the still water level: zeta clipped along part of the run
    x_pitched = make_state([0.0, 0.0, 0.0, 0.0, 0.3, 0.0], STATE[1])
    xs_pitched = np.tile(x_pitched, (N_BATCH, 1))
    rows = []
    cases = {
        "model forces Q": (
            lambda: old_model.model_forces(x[:3], R, x[7:]),
            lambda: new_model.model_forces(x[:3], R, x[7:]),
            lambda: batch_model_forces(new_model.params, xs[:, :3], Rs, nus),
            20000,
        ),
        "model evaluation (state derivative)": (
            lambda: old_model.state_derivative(x, TAU),
            lambda: new_model.state_derivative(x, TAU),
            lambda: batch_state_derivative(new_model.params, xs, taus),
            20000,
        ),
        "RK4 step": (
            lambda: old.rk4_step(old_model.state_derivative, x, TAU, 0.01),
            lambda: rk4_step(new_model.state_derivative, x, TAU, 0.01),
            lambda: batch_rk4_step(new_model.params, xs, taus, 0.01, 1),
            5000,
        ),
        "Morison load (24 strips x 100 JONSWAP components)": (
            lambda: old.morison_load(old_strips, old_sea, x, 12.3),
            lambda: morison_load(new_strips, new_sea, x, 12.3),
            lambda: batch_morison_load(
                new_strips.packed, new_strips.runs, new_strips.coefficients, new_sea.packed[None], xs, 12.3
            ),
            500,
        ),
        "Morison load, bow out of the water (pitch 0.3 rad)": (
            lambda: old.morison_load(old_strips, old_sea, x_pitched, 12.3),
            lambda: morison_load(new_strips, new_sea, x_pitched, 12.3),
            lambda: batch_morison_load(
                new_strips.packed,
                new_strips.runs,
                new_strips.coefficients,
                new_sea.packed[None],
                xs_pitched,
                12.3,
            ),
            500,
        ),
        "wind load": (
            lambda: old.wind_load(x[7:], 0.3, 8.0, 90.0, old_windage),
            lambda: wind_load(x[7:], 0.3, 8.0, 90.0, new_windage),
            lambda: batch_wind_load(new_windage.packed, nus, psi, speeds, directions),
            20000,
        ),
    }
    for name, (numpy_fn, one_fn, batch_fn, number) in cases.items():
        m = median_us(
            {
                "numpy": (numpy_fn, max(number // 20, 20), 1),
                "one": (one_fn, number, 1),
                "batch": (batch_fn, max(number // N_BATCH, 3), N_BATCH),
            }
        )
        rows.append((name, m["numpy"], m["one"], m["batch"]))
    return rows


def first_call() -> None:
    """Import the kernels and call each once; print the seconds (run in a fresh process)."""
    start = time.perf_counter()
    from ship_disturbance.morison import HullStrips, morison_load
    from ship_disturbance.waves import WaveField
    from ship_disturbance.wind import Windage, wind_load
    from ship_plant.dynamics import ShipModel, make_state
    from ship_plant.integration import rk4_step
    from ship_plant.kinematics import quaternion_to_rotation
    from ship_plant.vessel import load_vessel

    imported = time.perf_counter()
    vessel = load_vessel()
    model = ShipModel(vessel)
    x = make_state(*STATE)
    model.model_forces(x[:3], quaternion_to_rotation(x[3:7]), x[7:])
    rk4_step(model.state_derivative, x, TAU, 0.01)
    morison_load(
        HullStrips.from_vessel(vessel), WaveField.jonswap_sea(0.5, 3.0, 3.3, 90.0, 10.0, 100, 5), x, 0.0
    )
    wind_load(x[7:], 0.0, 8.0, 90.0, Windage.from_vessel(vessel))
    done = time.perf_counter()
    print(f"{imported - start:.3f} {done - start:.3f}")


def first_call_numpy() -> None:
    """first_call for the numpy baseline (the old modules, which imported scipy at the top)."""
    start = time.perf_counter()
    old = baseline("baseline_numpy")

    from ship_plant.vessel import load_vessel

    imported = time.perf_counter()
    vessel = load_vessel()
    model = old.ShipModel(vessel)
    x = old.make_state(*STATE)
    model.model_forces(x[:3], old.quaternion_to_rotation(x[3:7]), x[7:])
    old.rk4_step(model.state_derivative, x, TAU, 0.01)
    sea = old.WaveField.jonswap_sea(0.5, 3.0, 3.3, 90.0, 10.0, 100, 5)
    old.morison_load(old.HullStrips.from_vessel(vessel), sea, x, 0.0)
    old.wind_load(x[7:], 0.0, 8.0, 90.0, old.Windage.from_vessel(vessel))
    done = time.perf_counter()
    print(f"{imported - start:.3f} {done - start:.3f}")


def first_call_seconds(cache_dir: str | None, flag: str = "--first-call") -> tuple[float, float]:
    """(import s, import + first calls s) in a fresh process; cache_dir: NUMBA_CACHE_DIR (None: in tree)."""
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), flag],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    return float(out[0]), float(out[1])


def compile_rows() -> list[tuple[str, str]]:
    with tempfile.TemporaryDirectory() as cache:
        cold = first_call_seconds(cache)  # an empty cache: everything compiles
        warm = [first_call_seconds(cache) for _ in range(2)]  # fresh processes, loading from it
    numpy = first_call_seconds(None, "--first-call-numpy")
    return [
        ("numpy baseline, fresh process", f"{numpy[1]:.2f} s (imports {numpy[0]:.2f} s)"),
        ("kernels, first process (compiles, writes the cache)", f"{cold[1]:.2f} s (imports {cold[0]:.2f} s)"),
        *(
            (f"kernels, fresh process {k + 2} (loads the cache)", f"{w[1]:.2f} s (imports {w[0]:.2f} s)")
            for k, w in enumerate(warm)
        ),
    ]


def report_rows() -> list[tuple[str, str]]:
    """Rows for bench/report.py: one per kernel, numpy beside compiled, and the compile/cache times."""
    rows = []
    for name, numpy_us, one_us, batch_us in kernel_rows():
        rows.append(
            (
                name,
                f"numpy {numpy_us:,.1f} µs, compiled {one_us:,.1f} µs ({numpy_us / one_us:.0f}x), "
                f"N = {N_BATCH:,}: {batch_us:,.2f} µs per ship ({numpy_us / batch_us:.0f}x)",
            )
        )
    return rows + compile_rows()


def main() -> None:
    if "--first-call" in sys.argv:
        first_call()
        return
    if "--first-call-numpy" in sys.argv:
        first_call_numpy()
        return
    rows = kernel_rows()
    print(f"medians of {REPEATS}; numpy = the numpy baseline (bench/from_history.py), one ship a call")
    print(
        f"| kernel | numpy µs | compiled µs, N = 1 | ratio | compiled µs per ship, N = {N_BATCH:,} | ratio |"
    )
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name, numpy_us, one_us, batch_us in rows:
        print(
            f"| {name} | {numpy_us:,.1f} | {one_us:,.2f} | {numpy_us / one_us:.0f}x | {batch_us:,.2f} | "
            f"{numpy_us / batch_us:.0f}x |"
        )
    goals = {"RK4 step": 10.0, "Morison load (24 strips x 100 JONSWAP components)": 40.0}
    for name, _numpy_us, one_us, _ in rows:
        if name in goals:
            verdict = "met" if one_us <= goals[name] else "NOT met"
            print(f"goal {name} <= {goals[name]:.0f} µs (N = 1): {one_us:.1f} µs, {verdict}")
    print()
    for name, value in compile_rows():
        print(f"{name}: {value}")


if __name__ == "__main__":
    main()
