"""Allocation: bounds always held, exact when reachable, least squares when not, better than clipping."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ship_controller import allocation as al
from ship_controller.allocation import allocate, allocate_constraints, pseudo_inverse_clip, rate_bounds
from ship_plant.actuators import actuator_set_from_dict, default_actuator_file, load_actuator_set
from ship_plant.vessel import load_vessel

RHO = 1000.0
SET = load_actuator_set()
NU = np.array([1.5, 0.0, 0.0, 0.0, 0.0, 0.0])
B_CAT, LO_CAT, HI_CAT = SET.force_matrix(NU, RHO)
VESSEL = load_vessel()
M_INV = np.linalg.inv(VESSEL.mass_matrix)


def problem(seed: int, m: int = 6, n: int = 7):
    """A random allocation problem with a box around zero (scaled like N and N m)."""
    rng = np.random.default_rng(seed)
    B = rng.normal(size=(m, n)) * rng.choice([1.0, 8.0], size=(m, 1))
    lo = -rng.uniform(0.1, 2.0, n) * 1e4
    hi = rng.uniform(0.1, 2.0, n) * 1e4
    return rng, B, lo, hi


def objective(B, tau, f, eps):
    return float(np.sum((B @ f - tau) ** 2) + eps * np.sum(f**2))


def kkt_violation(B, tau, f, lo, hi, eps) -> float:
    """The largest projected-gradient component, relative to the gradient's scale (0 at the optimum)."""
    g = 2 * B.T @ (B @ f - tau) + 2 * eps * f
    at_lo, at_hi = f <= lo + 1e-9 * (hi - lo), f >= hi - 1e-9 * (hi - lo)
    pg = np.where(at_lo, np.minimum(g, 0.0), np.where(at_hi, np.maximum(g, 0.0), g))
    scale = 2 * np.linalg.norm(B.T @ tau) + 1.0
    return float(np.max(np.abs(pg)) / scale)


# -- bounds, exactness, least squares ----------------------------------------------------------
@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.01, 10.0), st.sampled_from(["catamaran", "random"]))
def test_bounds_always_held(seed, scale, which):
    rng, B, lo, hi = problem(seed)
    if which == "catamaran":
        B, lo, hi = B_CAT, LO_CAT, HI_CAT
    reach = np.abs(B) @ np.maximum(np.abs(lo), np.abs(hi))
    tau = rng.uniform(-1, 1, 6) * reach * scale
    for result in (allocate(B, tau, lo, hi), pseudo_inverse_clip(B, tau, lo, hi)):
        assert np.all((lo <= result.f) & (result.f <= hi))
        assert result.residual == pytest.approx(B @ result.f - tau)


@settings(max_examples=500, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["catamaran", "random", "wide", "rate-limited"]))
def test_exact_when_feasible(seed, which):
    rng, B, lo, hi = problem(seed, n=12 if which == "wide" else 7)
    weights = None
    if which == "catamaran":
        B, lo, hi = B_CAT, LO_CAT, HI_CAT
    if which == "rate-limited":  # a narrow box about the present force, weights M^-1 (as the controller)
        now = rng.uniform(LO_CAT, HI_CAT)
        step = (HI_CAT - LO_CAT) * rng.uniform(1e-4, 1e-2)
        B, lo, hi = B_CAT, np.maximum(LO_CAT, now - step), np.minimum(HI_CAT, now + step)
        weights = np.diag(M_INV).copy()
    f0 = rng.uniform(lo, hi)
    tau = B @ f0
    result = allocate(B, tau, lo, hi, weights=weights)
    assert result.exact
    assert np.linalg.norm(result.residual) <= 1e-9 * np.linalg.norm(tau) + 1e-9
    assert not result.fallback and result.solver == al._installed_auto()


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(1.5, 10.0), st.sampled_from(["catamaran", "random"]))
def test_least_squares_when_out_of_reach(seed, scale, which):
    rng, B, lo, hi = problem(seed)
    if which == "catamaran":
        B, lo, hi = B_CAT, LO_CAT, HI_CAT
    reach = np.abs(B) @ np.maximum(np.abs(lo), np.abs(hi))
    tau = rng.uniform(-1, 1, 6) * reach * scale
    result = allocate(B, tau, lo, hi)
    eps = 0.0  # polished: the least-squares residual itself is minimised (the eps -> 0 limit)
    # KKT: no descent direction left inside the box
    assert kkt_violation(B, tau, result.f, lo, hi, eps) < 1e-7
    # and no better point along projected-gradient steps of many lengths
    best = objective(B, tau, result.f, eps)
    g = 2 * B.T @ (B @ result.f - tau) + 2 * eps * result.f
    for t in np.logspace(-12, 0, 25) * np.max(hi - lo) / (np.linalg.norm(g) + 1e-300):
        trial = np.clip(result.f - t * g, lo, hi)
        assert objective(B, tau, trial, eps) >= best * (1 - 1e-9) - 1e-9
    for _ in range(20):  # random feasible points near it
        trial = np.clip(result.f + rng.normal(size=len(lo)) * 1e-3 * (hi - lo), lo, hi)
        assert objective(B, tau, trial, eps) >= best * (1 - 1e-9) - 1e-9


def infeasible_demands(count: int, seed: int = 7):
    rng = np.random.default_rng(seed)
    reach = np.abs(B_CAT) @ np.maximum(np.abs(LO_CAT), np.abs(HI_CAT))
    out = []
    while len(out) < count:
        tau = rng.uniform(-2, 2, 6) * reach
        if not allocate(B_CAT, tau, LO_CAT, HI_CAT).exact:
            out.append(tau)
    return out


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_qp_is_never_worse_than_pseudo_inverse_clip(seed):
    rng = np.random.default_rng(seed)
    reach = np.abs(B_CAT) @ np.maximum(np.abs(LO_CAT), np.abs(HI_CAT))
    tau = rng.uniform(-2, 2, 6) * reach
    qp, clip = allocate(B_CAT, tau, LO_CAT, HI_CAT), pseudo_inverse_clip(B_CAT, tau, LO_CAT, HI_CAT)
    eps = al.regularisation_weight(B_CAT)
    # the QP's objective is the least over the box; its residual can exceed clip's only by eps terms
    assert qp.residual_norm**2 <= clip.residual_norm**2 * (1 + 1e-9) + eps * np.sum(clip.f**2) + 1e-9


def test_qp_beats_pseudo_inverse_clip_on_infeasible_demands():
    demands = infeasible_demands(500)
    ratios = []
    for tau in demands:
        qp, clip = allocate(B_CAT, tau, LO_CAT, HI_CAT), pseudo_inverse_clip(B_CAT, tau, LO_CAT, HI_CAT)
        assert qp.residual_norm <= clip.residual_norm * (1 + 1e-9)
        ratios.append(qp.residual_norm / clip.residual_norm)
    ratios = np.array(ratios)
    better = float(np.mean(ratios < 1 - 1e-6))
    print(
        f"\nQP against pseudo-inverse + clip, 500 infeasible demands on the catamaran at 1.5 m/s: "
        f"strictly better on {better:.1%}, residual ratio median {np.median(ratios):.3f}, "
        f"min {ratios.min():.3f}"
    )
    assert better >= 0.9


# -- the constraint-space solve --------------------------------------------------------------
def without_fins():
    import yaml

    raw = yaml.safe_load(default_actuator_file().read_text())
    raw["actuators"] = [a for a in raw["actuators"] if a["kind"] != "fin"]
    return actuator_set_from_dict(raw)


def test_constraints_report_the_heave_residual_without_a_heave_actuator():
    s = without_fins()
    B, lo, hi = s.force_matrix(NU, RHO)
    A = np.zeros((2, 6))
    A[0, 2] = 1.0  # heave: w_dot = b
    A[1, 5] = 1.0  # yaw: r_dot = b
    demand = np.array([0.1, 0.002])  # b - A a
    result = allocate_constraints(A, M_INV, B, demand, lo, hi)
    assert result.residual[0] == pytest.approx(-0.1, rel=1e-9)  # nothing acts in heave
    assert abs(result.residual[1]) < 1e-8  # the yaw row is met
    assert not result.exact
    assert result.residual == pytest.approx(A @ M_INV @ B @ result.f - demand)
    diag = result.diagnostics(s.force_names, ("heave", "yaw"))
    assert diag["allocation.residual.heave"] == "-0.1" and diag["allocation.exact"] == "false"
    # with the fins (lift up or down) at speed, a heave demand within their 2 x 866 N is met
    demand = np.array([0.01, 0.002])  # 0.01 m/s^2 x M33 = 660 N
    result = allocate_constraints(A, M_INV, B_CAT, demand, LO_CAT, HI_CAT)
    assert result.exact and np.max(np.abs(result.residual)) < 1e-8


def test_constraints_least_actuator_effort_when_redundant():
    # only yaw asked: many f give it; the least |f| (H = I) is the pseudo-inverse's when inside the box
    A = np.zeros((1, 6))
    A[0, 5] = 1.0
    G = A @ M_INV @ B_CAT
    demand = np.array([1e-3])
    result = allocate_constraints(A, M_INV, B_CAT, demand, LO_CAT, HI_CAT)
    least = np.linalg.pinv(G) @ demand
    assert np.all((LO_CAT < least) & (least < HI_CAT))
    assert result.f == pytest.approx(least, rel=1e-5, abs=1e-3)
    # a heavier weight on the tunnel thruster moves effort to the rudders
    h = np.ones(7)
    h[SET.force_names.index("bow.force_y")] = 100.0
    shifted = allocate_constraints(A, M_INV, B_CAT, demand, LO_CAT, HI_CAT, force_weights=h)
    assert abs(shifted.f[4]) < abs(result.f[4])
    assert abs(shifted.residual[0]) < 1e-9


# -- helpers and fallbacks -------------------------------------------------------------------
def test_rate_bounds_intersect_and_never_empty():
    lo, hi = np.array([-10.0, -10.0, 0.0]), np.array([10.0, 10.0, 5.0])
    now, d = np.array([0.0, 9.5, 20.0]), np.array([1.0, 1.0, 2.0])
    new_lo, new_hi = rate_bounds(lo, hi, now, d)
    assert new_lo == pytest.approx([-1.0, 8.5, 18.0])  # 20 is 15 beyond the box: the nearest reachable
    assert new_hi == pytest.approx([1.0, 10.0, 18.0])
    assert np.all(new_lo <= new_hi)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match=r"f_min\[1\]"):
        allocate(np.eye(2), np.zeros(2), [0.0, 1.0], [1.0, 0.0])
    with pytest.raises(ValueError, match="weights"):
        allocate(np.eye(2), np.zeros(2), [0.0, 0.0], [1.0, 1.0], weights=[1.0, -1.0])
    with pytest.raises(ValueError, match="solver"):
        allocate(np.eye(2), np.zeros(2), [0.0, 0.0], [1.0, 1.0], solver="simplex")


def test_a_failing_solver_falls_back_to_bvls(monkeypatch):
    def broken(*args):
        raise RuntimeError("solver died")

    monkeypatch.setitem(al._SOLVE, al._installed_auto(), broken)
    tau = B_CAT @ (0.5 * HI_CAT)
    result = allocate(B_CAT, tau, LO_CAT, HI_CAT)
    assert result.solver == "bvls" and result.fallback and result.exact
    monkeypatch.setitem(al._SOLVE, "bvls", broken)
    result = allocate(B_CAT, tau, LO_CAT, HI_CAT)
    assert result.solver == "pinv_clip" and result.fallback


@pytest.mark.parametrize("solver", al.SOLVERS)
def test_every_solver_gives_the_same_residual(solver):
    """The same least residual; f itself may differ along directions that leave the residual
    unchanged (the catamaran's B has rank 5: pitch is 0.85 x surge), by the eps-sized term."""
    if solver not in ("bvls", "trf") and importlib.util.find_spec(solver) is None:
        pytest.skip(f"{solver} is not installed")
    reference = [allocate(B_CAT, tau, LO_CAT, HI_CAT, solver="bvls") for tau in infeasible_demands(20)]
    for ref, tau in zip(reference, infeasible_demands(20), strict=True):
        result = allocate(B_CAT, tau, LO_CAT, HI_CAT, solver=solver)
        assert not result.fallback and result.solver == solver
        assert result.residual_norm == pytest.approx(ref.residual_norm, rel=1e-6)
        assert np.all((LO_CAT <= result.f) & (result.f <= HI_CAT))


def test_weights_choose_what_to_give_up():
    tau = np.array([0.0, 0.0, 0.0, 0.0, 1e6, 0.0])  # a pitch moment far beyond reach, and nothing else
    plain = allocate(B_CAT, tau, LO_CAT, HI_CAT)
    w = np.ones(6)
    w[0] = 1e4  # surge must stay 0: the thrusts (the only pitch source, M = 0.85 X) are held
    weighted = allocate(B_CAT, tau, LO_CAT, HI_CAT, weights=w)
    assert abs(weighted.residual[0]) < abs(plain.residual[0])
