"""The controller's compiled batch kernels: equal to the numpy code they replaced, and batch = N single calls.

reference_numbers.json holds inputs and outputs of the old numpy code (bench/baseline_controller_numpy.py
of commit 23f00bd, read by bench/from_history.py), written by
bench/make_controller_reference_numbers.py before the kernels replaced it.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from ship_controller.constraints import CompiledConstraints, Constraint, ConstraintError
from ship_controller.control_law import ConstrainedMotionController
from ship_controller.fundamental_equation import ConstraintForce
from ship_controller.path import PathSpec, path_constraints
from ship_controller.uncertainty_control import (
    CompensationGains,
    UncertaintyCompensator,
    implicit_switching_argument,
    switching,
)
from ship_plant.dynamics import ShipModel, make_state
from ship_plant.vessel import load_vessel

REFERENCE = json.loads((Path(__file__).parent / "reference_numbers.json").read_text())
RTOL = 1e-12
NOMINAL = ShipModel(load_vessel())


def close(actual, expected, scale=None):
    """Relative to 1e-12 of the largest magnitude of the expected array (zeros compare absolutely)."""
    expected = np.asarray(expected, dtype=float)
    scale = (np.abs(expected).max() if expected.size else 0.0) if scale is None else scale
    np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=RTOL * scale)


def constraint_list(spec: dict) -> list[Constraint]:
    out = [Constraint(*c) for c in spec["constraints"]]
    if "path" in spec:
        out += path_constraints(PathSpec(**spec["path"]))
    return out


SETS = {
    name: CompiledConstraints(constraint_list(spec)) for name, spec in REFERENCE["constraint_sets"].items()
}


@pytest.mark.parametrize("name", list(SETS))
def test_constraint_rows_equal_the_numpy_reference_and_batch_equals_single(name):
    cases = [c for c in REFERENCE["constraints"] if c["set"] == name]
    compiled = SETS[name]
    for c in cases:
        ev = compiled.evaluate(np.array(c["eta"]), np.array(c["nu"]), c["t"])
        for field in ("A", "b", "value", "rate"):
            close(getattr(ev, field), c[field])
    eta, nu = np.array([c["eta"] for c in cases]), np.array([c["nu"] for c in cases])
    t = np.array([c["t"] for c in cases])
    batch = compiled.evaluate_batch(eta, nu, t)
    assert batch.A.shape == (len(cases), compiled.m, 6) and batch.b.shape == (len(cases), compiled.m)
    for i in range(len(cases)):
        single = compiled.evaluate(eta[i], nu[i], t[i])
        for field in ("A", "b", "value", "rate"):
            np.testing.assert_array_equal(getattr(batch, field)[i], getattr(single, field))


def test_constraint_force_equals_the_numpy_reference():
    for c in REFERENCE["constraint_forces"]:
        force = ConstraintForce(np.array(c["M"]), c["tolerance"])
        s = force.solve(np.array(c["A"]), np.array(c["b"]), np.array(c["Q"]))
        if c["conditioning"] < 1e-12:
            # Exactly dependent rows: sigma_min is rounding noise (~1e-16 sigma_max, different in
            # numpy's and numba's LAPACK), which the damped inverse sigma / eps^2 turns into
            # 1e-16 / tolerance^2 of the force: the formula's own sensitivity (measured 8.8e-11
            # and 1.6e-11 at tolerance 1e-3).
            rtol = 1e-15 / c["tolerance"] ** 2
            scale = np.abs(c["force"]).max()
            np.testing.assert_allclose(s.force, c["force"], rtol=rtol, atol=rtol * scale)
        else:
            close(s.force, c["force"])
        assert s.conditioning == pytest.approx(c["conditioning"], rel=RTOL, abs=RTOL)  # unit-free, in [0, 1]
        assert s.residual == pytest.approx(c["residual"], rel=1e-9, abs=RTOL * (1 + np.abs(c["b"]).max()))
        assert s.damped == c["damped"]


def test_constraint_force_batch_equals_single_calls():
    rng = np.random.default_rng(7)
    force = ConstraintForce(NOMINAL.M)
    n, m = 9, 3
    A, b, Q = rng.normal(size=(n, m, 6)), rng.normal(size=(n, m)), rng.normal(size=(n, 6)) * 1e3
    A[4, 2] = A[4, 0]  # a conflicting ship among well-conditioned ones
    A[5] = np.nan  # a non-finite one: NaN, and no exception for the others
    batch = force.solve_batch(A, b, Q)
    assert batch.force.shape == (n, 6) and batch.conditioning.shape == (n,)
    assert np.all(np.isnan(batch.force[5])) and not batch.damped[5]
    for i in (0, 1, 2, 3, 4, 6, 7, 8):
        single = force.solve(A[i], b[i], Q[i])
        np.testing.assert_array_equal(batch.force[i], single.force)
        assert (batch.conditioning[i], batch.residual[i], batch.damped[i]) == (
            single.conditioning,
            single.residual,
            single.damped,
        )
    assert batch.damped[4] and not batch.damped[0]


def test_switching_and_its_implicit_solve_equal_the_numpy_reference():
    ref = REFERENCE["switching"]
    s = np.array(ref["s"])
    for c in ref["cases"]:
        close(implicit_switching_argument(c["kind"], s, c["dt"], ref["gain"], ref["epsilon"]), c["implicit"])
        close(switching(c["kind"], s, ref["gain"], ref["epsilon"]), c["switching"])


def test_compensator_equals_the_numpy_reference():
    for run in REFERENCE["compensator"]:
        gains = CompensationGains(k=run["k"], epsilon=run["epsilon"])
        comp = UncertaintyCompensator(NOMINAL.M, gains, run["kind"], run["discretisation"])
        for step in run["steps"]:
            Qu, s = comp.step(np.array(step["nu"]), step["dt"], np.array(step["acceleration"]))
            close(Qu, step["Qu"])
            close(s, step["s"])


def test_compensator_batch_with_gains_per_ship_equals_single_compensators():
    rng = np.random.default_rng(11)
    n = 5
    gains = [CompensationGains(k=float(k)) for k in rng.uniform(1, 20, n)]
    for kind in ("cube", "sat", "tanh"):
        batch = UncertaintyCompensator(NOMINAL.M, gains, kind, ships=n)
        singles = [UncertaintyCompensator(NOMINAL.M, g, kind) for g in gains]
        for j in range(6):
            nu, acc, dt = rng.normal(0, 0.5, (n, 6)), rng.normal(0, 0.2, (n, 6)), 0.0 if j == 0 else 0.01
            Qu, s = batch.step_batch(nu, dt, acc)
            for i in range(n):
                Qu_i, s_i = singles[i].step(nu[i], dt, acc[i])
                np.testing.assert_array_equal(Qu[i], Qu_i)
                np.testing.assert_array_equal(s[i], s_i)
        np.testing.assert_array_equal(batch.nu_hat[3], singles[3].nu_hat)


REFERENCE_SETS = {"paper": "paper", "sailing": "sailing", "mixed": "mixed"}


@pytest.mark.parametrize("run", REFERENCE["control_steps"], ids=lambda r: f"{r['set']}-{r['compensate']}")
def test_control_steps_equal_the_numpy_reference(run):
    compensator = UncertaintyCompensator(NOMINAL.M) if run["compensate"] else None
    controller = ConstrainedMotionController(NOMINAL, SETS[run["set"]], compensator)
    for step in run["steps"]:
        out = controller.step(np.array(step["x"]), step["t"])
        # forces to 1e-12 of the step's largest force: Q^u adds M u_ddot to Q^c
        scale = max(np.abs(step["constraint_force"]).max(), np.abs(step["uncertainty_force"]).max())
        close(out.constraint_force, step["constraint_force"], scale)
        close(out.uncertainty_force, step["uncertainty_force"], scale)
        close(out.sliding_variable, step["sliding_variable"])
        for field in ("A", "b", "value", "rate"):
            close(getattr(out.constraints, field), step[field])
        assert out.singular == step["singular"] and out.damped == step["damped"]
        assert out.conditioning == pytest.approx(step["conditioning"], rel=RTOL, abs=RTOL)
        assert out.residual == pytest.approx(
            step["residual"], rel=1e-9, abs=RTOL * (1 + np.abs(step["b"]).max())
        )


@pytest.mark.parametrize("compensate", [True, False])
def test_control_step_batch_equals_single_controllers(compensate):
    rng = np.random.default_rng(5)
    n = 6
    compiled = SETS["sailing"]
    batch = ConstrainedMotionController(
        NOMINAL, compiled, UncertaintyCompensator(NOMINAL.M, ships=n) if compensate else None
    )
    singles = [
        ConstrainedMotionController(
            NOMINAL, compiled, UncertaintyCompensator(NOMINAL.M) if compensate else None
        )
        for _ in range(n)
    ]
    for k in range(5):
        etas = np.array([3.0, 9.0, 0.0, 0.0, 0.0, 1.4]) + rng.normal(0, 0.05, (n, 6))
        etas[2, 4] = np.pi / 2 - 1e-4  # one ship within the singular pitch margin
        x = np.array([make_state(e, rng.normal(0, 0.3, 6)) for e in etas])
        out = batch.step_batch(x, 0.01 * k)
        assert out.constraint_force.shape == (n, 6) and out.constraints.A.shape == (n, compiled.m, 6)
        assert out.singular.tolist() == [i == 2 for i in range(n)]
        for i in range(n):
            o = singles[i].step(x[i], 0.01 * k)
            np.testing.assert_array_equal(out.constraint_force[i], o.constraint_force)
            np.testing.assert_array_equal(out.uncertainty_force[i], o.uncertainty_force)
            np.testing.assert_array_equal(out.sliding_variable[i], o.sliding_variable)
            np.testing.assert_array_equal(out.constraints.b[i], o.constraints.b)
            assert (out.conditioning[i], out.residual[i], out.damped[i]) == (
                o.conditioning,
                o.residual,
                o.damped,
            )


def test_a_batch_needs_a_compensator_of_as_many_ships():
    controller = ConstrainedMotionController(
        NOMINAL, SETS["paper"], UncertaintyCompensator(NOMINAL.M, ships=3)
    )
    with pytest.raises(ValueError, match="2 ships for a compensator of 3"):
        controller.step_batch(np.tile(make_state(np.zeros(6), np.zeros(6)), (2, 1)), 0.0)


def test_sets_that_differ_only_in_numbers_share_their_generated_kernels():
    a = CompiledConstraints([Constraint("roll", "phi", 4.0, 4.0), Constraint("path", "x**2 - y", 1.0, 2.0)])
    b = CompiledConstraints([Constraint("roll", "phi", 1.0, 3.0), Constraint("path", "x**2 - y", 0.5, 2.5)])
    c = CompiledConstraints([Constraint("roll", "phi", 4.0, 4.0), Constraint("path", "x**3 - y", 1.0, 2.0)])
    assert a.kernels is b.kernels and a.kernels is not c.kernels
    assert a.constants.tolist() == [[4.0, 1.0, 4.0, 2.0]] and b.constants.tolist() == [[1.0, 0.5, 3.0, 2.5]]
    assert Path(a.kernels.__file__).read_text().startswith('"""GENERATED')
    parabolas = [
        path_constraints(PathSpec(f"y - {y0!r} - {k!r}*(x - {x0!r})**2", U))
        for y0, k, x0, U in ((1.0, 0.1, 2.0, 1.0), (-4.0, 0.02, -7.5, 2.0))
    ]
    assert CompiledConstraints(parabolas[0]).kernels is CompiledConstraints(parabolas[1]).kernels


def test_a_stack_of_sets_gives_each_ship_its_own_numbers():
    rng = np.random.default_rng(2)
    specs = [
        PathSpec(f"y - {k!r}*(x - {x0!r})**2", speed, -1)
        for k, x0, speed in ((1.0, 0.5, 1.0), (0.5, 1.0, 1.5), (0.02, -3.0, 2.0))
    ]
    sets = [
        CompiledConstraints([Constraint("roll", "phi", 4.0 + i, 4.0), *path_constraints(s)])
        for i, s in enumerate(specs)
    ]
    stacked = CompiledConstraints.stack(sets)
    n = len(sets)
    assert stacked.constants.shape[0] == n
    eta, nu = rng.normal(0, 0.3, (n, 6)), rng.normal(0, 1, (n, 6))
    rows = stacked.evaluate_batch(eta, nu, 0.3)
    for i in range(n):
        np.testing.assert_array_equal(rows.b[i], sets[i].evaluate(eta[i], nu[i], 0.3).b)
    batch = ConstrainedMotionController(NOMINAL, stacked, UncertaintyCompensator(NOMINAL.M, ships=n))
    singles = [ConstrainedMotionController(NOMINAL, c, UncertaintyCompensator(NOMINAL.M)) for c in sets]
    for k in range(3):
        x = np.array(
            [make_state(np.r_[eta[i, :3] + [3, 9, 0], 0.01, 0.0, 1.0], nu[i] * 0.1) for i in range(n)]
        )
        out = batch.step_batch(x, 0.01 * k)
        for i in range(n):
            np.testing.assert_array_equal(out.total[i], singles[i].step(x[i], 0.01 * k).total)
    with pytest.raises(ConstraintError, match="differ in more than their numbers"):
        CompiledConstraints.stack([sets[0], SETS["paper"]])
