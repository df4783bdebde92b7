"""The controller's compiled kernels beside the numpy code they replaced, measured in this one run.

    .venv/bin/python bench/bench_controller_kernels.py          # the table, then the compile/cache times
    .venv/bin/python bench/bench_controller_kernels.py --first-call [numpy]   # (internal) start-up

Each figure is the median of REPEATS timings of a loop of calls, numpy
(bench/from_history.py: the old code, one ship a call, on today's compiled plant model)
and compiled side by side, interleaved: the machine is shared.  Compiled: through the one-ship
wrapper the node calls (N = 1), and the batch kernel at N = 1,000 ships per call,
given per ship.  Ratio = numpy / compiled.  Then the start-up: in fresh processes, import,
build a controller (sympy parses, derives and the kernels compile, or everything loads) and
step once, with empty caches (NUMBA_CACHE_DIR and SHIP_KERNEL_DIR temporary folders:
everything compiles, the plant's kernels too), and twice more loading them; beside the
numpy baseline.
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
STEPS = 200  # distinct states cycled through (one ship), or steps of the batch
GOAL_US = 20.0  # issue #13: control step (Q^c + Q^u) <= 20 µs


def paper_constraints():
    from ship_controller.constraints import Constraint

    return [Constraint("roll", "phi", 4.0, 4.0), Constraint("path", "x**2 - y", 1.0, 2.0)]


def sailing_constraints():
    from ship_controller.constraints import Constraint
    from ship_controller.path import PathSpec, path_constraints

    return [Constraint("roll", "phi", 4.0, 4.0), *path_constraints(PathSpec("x**2 - y", 1.0, -1))]


def states(rng, n: int) -> np.ndarray:
    from ship_plant.dynamics import make_state

    return np.array(
        [
            make_state([3 + rng.normal(), 9 + rng.normal(), 0, 0.01, 0.01, 0.1], rng.normal(0, 0.1, 6))
            for _ in range(n)
        ]
    )


def median_us(candidates: dict[str, tuple], repeats: int = REPEATS) -> dict[str, float]:
    """{name: median µs per call (or per ship)}: candidates (fn(k), calls, ships per call) timed in turn."""
    samples: dict[str, list[float]] = {name: [] for name in candidates}
    for fn, _calls, _per in candidates.values():
        fn(0)  # warm up
    for _ in range(repeats):
        for name, (fn, calls, per) in candidates.items():
            start = time.perf_counter()
            for k in range(calls):
                fn(k)
            samples[name].append((time.perf_counter() - start) / calls / per * 1e6)
    return {name: statistics.median(s) for name, s in samples.items()}


def set_rows(old, nominal, one, many, label, constraints) -> list[tuple[str, float, float, float]]:
    """The control step, the constraint rows and Q^c of one constraint set."""
    from ship_controller.constraints import CompiledConstraints
    from ship_controller.control_law import ConstrainedMotionController
    from ship_controller.uncertainty_control import UncertaintyCompensator
    from ship_plant.integration import state_to_eta
    from ship_plant.kinematics import quaternion_to_rotation

    dt = 0.01
    out = []
    m = len(constraints)
    old_c, new_c = old.CompiledConstraints(constraints), CompiledConstraints(constraints)
    old_ctl = old.ConstrainedMotionController(nominal, old_c, old.UncertaintyCompensator(nominal.M))
    new_ctl = ConstrainedMotionController(nominal, new_c, UncertaintyCompensator(nominal.M))
    batch_ctl = ConstrainedMotionController(nominal, new_c, UncertaintyCompensator(nominal.M, ships=N_BATCH))
    # equal before timing (the tests hold them to 1e-12 of the reference numbers)
    a, b = old_ctl.step(one[0], 0.0), new_ctl.step(one[0], 0.0)
    np.testing.assert_allclose(b.total, a.total, rtol=1e-9, atol=1e-9 * np.abs(a.total).max())
    m_us = median_us(
        {
            "numpy": (lambda k: old_ctl.step(one[k % STEPS], (k + 1) * dt), STEPS, 1),
            "one": (lambda k: new_ctl.step(one[k % STEPS], (k + 1) * dt), 10 * STEPS, 1),
            "batch": (lambda k: batch_ctl.step_batch(many, (k + 1) * dt), 5, N_BATCH),
        }
    )
    out.append((f"control step Q^c + Q^u, {label} (m = {m})", m_us["numpy"], m_us["one"], m_us["batch"]))

    etas = state_to_eta(one)
    nus = np.ascontiguousarray(one[:, 7:])
    many_eta, many_nu = state_to_eta(many), np.ascontiguousarray(many[:, 7:])
    m_us = median_us(
        {
            "numpy": (lambda k: old_c.evaluate(etas[k % STEPS], nus[k % STEPS], 0.1), STEPS, 1),
            "one": (lambda k: new_c.evaluate(etas[k % STEPS], nus[k % STEPS], 0.1), 10 * STEPS, 1),
            "batch": (lambda k: new_c.evaluate_batch(many_eta, many_nu, 0.1), 5, N_BATCH),
        }
    )
    out.append((f"constraint rows A, b, {label}", m_us["numpy"], m_us["one"], m_us["batch"]))

    A = new_c.evaluate_batch(etas, nus, 0.1)
    Qs = np.array([nominal.model_forces(x[:3], quaternion_to_rotation(x[3:7]), x[7:]) for x in one])
    many_ev = new_c.evaluate_batch(many_eta, many_nu, 0.1)
    many_Q = np.tile(Qs[0], (N_BATCH, 1))
    old_f, new_f = old_ctl.constraint_force, new_ctl.constraint_force
    m_us = median_us(
        {
            "numpy": (lambda k: old_f.solve(A.A[k % STEPS], A.b[k % STEPS], Qs[k % STEPS]), STEPS, 1),
            "one": (lambda k: new_f.solve(A.A[k % STEPS], A.b[k % STEPS], Qs[k % STEPS]), 10 * STEPS, 1),
            "batch": (lambda k: new_f.solve_batch(many_ev.A, many_ev.b, many_Q), 5, N_BATCH),
        }
    )
    out.append((f"Q^c (SVD, damped), {label}", m_us["numpy"], m_us["one"], m_us["batch"]))
    return out


def rows() -> list[tuple[str, float, float, float]]:
    """[(what, numpy µs, compiled µs at N = 1, compiled µs per ship at N = 1,000)]."""
    old = baseline("baseline_controller_numpy")

    from ship_controller.uncertainty_control import UncertaintyCompensator
    from ship_plant.dynamics import ShipModel
    from ship_plant.vessel import load_vessel

    nominal = ShipModel(load_vessel())
    rng = np.random.default_rng(0)
    one = states(rng, STEPS)
    many = states(rng, N_BATCH)
    dt = 0.01
    out = []
    for label, constraints in (
        ("roll + path", paper_constraints()),
        ("roll + path group", sailing_constraints()),
    ):
        out += set_rows(old, nominal, one, many, label, constraints)
    old_u, new_u = old.UncertaintyCompensator(nominal.M), UncertaintyCompensator(nominal.M)
    batch_u = UncertaintyCompensator(nominal.M, ships=N_BATCH)
    nus = np.ascontiguousarray(one[:, 7:])
    acc = rng.normal(0, 0.1, (STEPS, 6))
    many_nu, many_acc = np.ascontiguousarray(many[:, 7:]), rng.normal(0, 0.1, (N_BATCH, 6))
    m_us = median_us(
        {
            "numpy": (lambda k: old_u.step(nus[k % STEPS], dt, acc[k % STEPS]), STEPS, 1),
            "one": (lambda k: new_u.step(nus[k % STEPS], dt, acc[k % STEPS]), 10 * STEPS, 1),
            "batch": (lambda k: batch_u.step_batch(many_nu, dt, many_acc), 5, N_BATCH),
        }
    )
    out.append(("Q^u (implicit cube)", m_us["numpy"], m_us["one"], m_us["batch"]))
    return out


def first_call(numpy: bool) -> None:
    """Import, build the paper's controller and step once; print the seconds (run in a fresh process)."""
    start = time.perf_counter()
    if numpy:
        mod = baseline("baseline_controller_numpy")

        CompiledConstraints, Controller = mod.CompiledConstraints, mod.ConstrainedMotionController
        Compensator = mod.UncertaintyCompensator
    else:
        from ship_controller.constraints import CompiledConstraints
        from ship_controller.control_law import ConstrainedMotionController as Controller
        from ship_controller.uncertainty_control import UncertaintyCompensator as Compensator
    from ship_plant.dynamics import ShipModel, make_state
    from ship_plant.vessel import load_vessel

    imported = time.perf_counter()
    nominal = ShipModel(load_vessel())
    plant = time.perf_counter()
    controller = Controller(nominal, CompiledConstraints(paper_constraints()), Compensator(nominal.M))
    controller.step(make_state([3.0, 9.0, 0, 0, 0, 0], np.zeros(6)), 0.0)
    done = time.perf_counter()
    print(f"{imported - start:.3f} {plant - imported:.3f} {done - plant:.3f} {done - start:.3f}")


def first_call_seconds(env_dirs: dict[str, str], numpy: bool = False) -> list[float]:
    env = {**os.environ, **env_dirs}
    args = [sys.executable, str(Path(__file__).resolve()), "--first-call"] + (["numpy"] if numpy else [])
    out = subprocess.run(args, env=env, capture_output=True, text=True, check=True).stdout.split()
    return [float(v) for v in out]


def compile_rows() -> list[tuple[str, str]]:
    def text(s):
        parts = f"imports {s[0]:.2f} s, plant model {s[1]:.2f} s, controller + first step {s[2]:.2f} s"
        return f"{s[3]:.2f} s ({parts})"

    with tempfile.TemporaryDirectory() as numba_dir, tempfile.TemporaryDirectory() as gen_dir:
        dirs = {"NUMBA_CACHE_DIR": numba_dir, "SHIP_KERNEL_DIR": gen_dir}
        cold = first_call_seconds(dirs)  # empty caches: everything compiles
        warm = [first_call_seconds(dirs) for _ in range(2)]
    with tempfile.TemporaryDirectory() as gen_dir:  # the plant's cache as it is, a new constraint set
        new_set = first_call_seconds({"SHIP_KERNEL_DIR": gen_dir})
    numpy = first_call_seconds({}, numpy=True)
    return [
        ("numpy baseline, fresh process", text(numpy)),
        ("kernels, first process, empty caches (all compile, plant's too)", text(cold)),
        ("kernels, plant's cached, a new constraint set (derive + compile)", text(new_set)),
        *((f"kernels, fresh process {k + 2} (loads the caches)", text(w)) for k, w in enumerate(warm)),
    ]


def report_rows() -> list[tuple[str, str]]:
    """Rows for bench/report.py: each step numpy beside compiled (N = 1 and 1,000), then the start-up."""
    out = [
        (
            name,
            f"numpy {numpy_us:,.1f} µs, compiled {one_us:,.1f} µs ({numpy_us / one_us:.0f}x), "
            f"N = {N_BATCH:,}: {batch_us:,.2f} µs per ship ({numpy_us / batch_us:.0f}x)",
        )
        for name, numpy_us, one_us, batch_us in rows()
    ]
    return out + compile_rows()


def main() -> None:
    if "--first-call" in sys.argv:
        first_call("numpy" in sys.argv)
        return
    table = rows()
    print(f"medians of {REPEATS}; numpy = bench/from_history.py, one ship a call")
    print(f"| step | numpy µs | compiled µs, N = 1 | ratio | compiled µs per ship, N = {N_BATCH:,} | ratio |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name, numpy_us, one_us, batch_us in table:
        print(
            f"| {name} | {numpy_us:,.1f} | {one_us:,.2f} | {numpy_us / one_us:.0f}x | {batch_us:,.2f} | "
            f"{numpy_us / batch_us:.0f}x |"
        )
    for name, _numpy_us, one_us, _ in table:
        if name.startswith("control step"):
            verdict = "met" if one_us <= GOAL_US else "NOT met"
            print(f"goal: {name} <= {GOAL_US:.0f} µs (N = 1): {one_us:.1f} µs, {verdict}")
    print()
    for name, value in compile_rows():
        print(f"{name}: {value}")


if __name__ == "__main__":
    main()
