"""Control allocation: from a desired generalised force to bounded actuator forces (ROS-free).

The controller asks for tau (6,) in body FRD about CO; the actuators can give tau = B f for
force variables f within bounds (ship_plant.actuators.ActuatorSet.force_matrix).  Three ways:

* `allocate`: weighted, bounded least squares
      min ||W^1/2 (B f - tau)||^2 + eps ||H^1/2 f||^2   s.t.  f_min <= f <= f_max,
  a strictly convex QP (eps > 0), solved by the dense dual active-set solver DAQP (Arnström,
  Bemporad & Axehill 2022, IEEE Trans. Automatic Control 67(8)), chosen with figures
  (bench/bench_allocation.py; `SOLVERS` lists the others).  It is never infeasible in the
  optimisation sense: the box is the only constraint.  "Infeasible" here means that no f in
  the box gives B f = tau: the result is then the weighted least-squares compromise, with
  `exact` False and the residual B f - tau reported.  If the solver fails (an error, or not
  installed) the fallback is scipy's bounded-variable least squares (`bvls`) on the same
  problem, and if that fails too the clipped pseudo-inverse; `solver` and `fallback` say
  which ran.
  eps (1e-8 of |W^1/2 B H^-1/2|_F^2) makes f unique where B has a null space (the
  catamaran's B has rank 5: pitch is 0.85 x surge) and the QP strictly convex; DAQP needs it
  that large (at 1e-10 it finds the Hessian singular).  Its price, a residual of ~ 1e-7 of
  tau on a reachable demand, is then taken back: the polish holds the variables at a bound
  and solves the others by minimum-norm least squares (the eps -> 0 limit); where a
  projected gradient is still left (eps chose another active set, 1-3 % of narrow
  rate-limited boxes), an active-set iteration (the steps of Stark & Parker's BVLS) from
  there finishes it.  Problems are normalised (each variable by its bound, the objective
  by its scale) before a solver sees them: their tolerances are absolute.
* `pseudo_inverse_clip`: Fossen's unconstrained weighted pseudo-inverse, then clipped: the
  reference the QP is measured against.
* `allocate_constraints`: the fundamental equation for an underactuated ship.  With
  nu_dot = a + M^-1 B f the constraints A nu_dot = b ask A M^-1 B f = b - A a; f is the
  least-squares solution within bounds, least in the actuators' metric H (to eps), and the
  residual per constraint row A M^-1 B f - (b - A a) is what the actuators cannot do
  (heave, pitch): reported, not silently dropped.

Bounds that also hold the rate limits (f within max_change of the present force) are the
caller's: `rate_bounds` intersects them.
"""

from __future__ import annotations

import functools
import importlib.util
from dataclasses import dataclass

import numpy as np

Array = np.ndarray

# The solvers allocate can use; "auto" is the first installed of _AUTO_ORDER.
SOLVERS = ("quadprog", "daqp", "osqp", "bvls", "trf")
_AUTO_ORDER = ("daqp", "bvls")  # daqp: fastest exact solver in bench/bench_allocation.py
DEFAULT_REGULARISATION = 1e-8  # eps relative to |W^1/2 B H^-1/2|_F^2 (sum of sigma_i^2): unit-free
EXACT_TOLERANCE = 1e-6  # |W^1/2 r| <= this * max(|W^1/2 tau|, 1): "exact"
_BOUND_TOLERANCE = 1e-9  # relative to the box size: "saturated"
_KKT_TOLERANCE = 1e-12  # projected gradient relative to |Bs^T ts|: no descent left


@dataclass(frozen=True)
class AllocationResult:
    """An allocation, with what /diagnostics needs to say how well it went."""

    f: Array  # (n_f,) force variables, within [f_min, f_max]
    residual: Array  # (m,) achieved minus demanded: B f - tau, or A M^-1 B f - (b - A a)
    saturated: Array  # (n_f,) bool, f at a bound
    exact: bool  # the weighted residual within EXACT_TOLERANCE of the demand's size
    solver: str  # which solver produced f
    fallback: bool  # the requested solver failed and another produced f
    demand_norm: float  # |W^1/2 tau| (or of b - A a)

    @property
    def residual_norm(self) -> float:
        return float(np.linalg.norm(self.residual))

    @property
    def n_saturated(self) -> int:
        return int(np.count_nonzero(self.saturated))

    def diagnostics(self, force_names: tuple[str, ...] | None = None, row_names=None) -> dict[str, str]:  # type: ignore[no-untyped-def]
        """Key-value pairs for a diagnostic_msgs/DiagnosticStatus."""
        names = force_names or tuple(f"f{i}" for i in range(len(self.f)))
        rows = row_names or tuple(f"row{i}" for i in range(len(self.residual)))
        out = {
            "allocation.solver": self.solver,
            "allocation.fallback": str(self.fallback).lower(),
            "allocation.exact": str(self.exact).lower(),
            "allocation.residual_norm": f"{self.residual_norm:.6g}",
            "allocation.saturated": ",".join(n for n, s in zip(names, self.saturated, strict=True) if s),
        }
        out.update({f"allocation.residual.{r}": f"{v:.6g}" for r, v in zip(rows, self.residual, strict=True)})
        return out


def _diag(weights: Array | None, n: int, what: str) -> Array:
    """Positive diagonal weights (ones by default)."""
    if weights is None:
        return np.ones(n)
    w = np.asarray(weights, dtype=float).reshape(-1)
    if w.shape != (n,) or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValueError(f"{what}: expected {n} positive finite weights, got {weights!r}")
    return w


def _check_bounds(f_min: Array, f_max: Array, n: int) -> tuple[Array, Array]:
    lo = np.asarray(f_min, dtype=float).reshape(-1)
    hi = np.asarray(f_max, dtype=float).reshape(-1)
    if lo.shape != (n,) or hi.shape != (n,):
        raise ValueError(f"bounds: expected {n} lower and upper bounds, got {lo.shape} and {hi.shape}")
    bad = np.flatnonzero(~(lo <= hi))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"bounds: f_min[{i}] = {lo[i]!r} > f_max[{i}] = {hi[i]!r} (an empty box)")
    return lo, hi


def regularisation_weight(Bs: Array, regularisation: float = DEFAULT_REGULARISATION) -> float:
    """eps of the objective: regularisation times |Bs|_F^2 (Bs = W^1/2 B H^-1/2), so unit-free."""
    return regularisation * max(float(np.einsum("ij,ij->", Bs, Bs)), np.finfo(float).tiny)


def rate_bounds(f_min: Array, f_max: Array, f_now: Array, max_change: Array) -> tuple[Array, Array]:
    """The box intersected with [f_now - max_change, f_now + max_change] (a rate limit over a step).

    Where the two do not overlap (f_now outside the box by more than max_change) the
    interval collapses onto the reachable point nearest the box, so the result is never empty."""
    lo, hi = np.asarray(f_min, dtype=float), np.asarray(f_max, dtype=float)
    now, d = np.asarray(f_now, dtype=float), np.abs(np.asarray(max_change, dtype=float))
    new_lo, new_hi = np.maximum(lo, now - d), np.minimum(hi, now + d)
    empty = new_lo > new_hi
    point = np.clip(np.clip(now, lo, hi), now - d, now + d)
    return np.where(empty, point, new_lo), np.where(empty, point, new_hi)


def _scaled(B: Array, tau: Array, weights: Array | None, force_weights: Array | None):  # type: ignore[no-untyped-def]
    """B_s = W^1/2 B H^-1/2 and tau_s = W^1/2 tau; f = H^-1/2 g maps the scaled variable back."""
    m, n = B.shape
    w = np.sqrt(_diag(weights, m, "weights"))
    h = 1.0 / np.sqrt(_diag(force_weights, n, "force_weights"))
    if weights is None and force_weights is None:
        return B, tau, w, h
    return (w[:, None] * B) * h[None, :], w * tau, w, h


def pseudo_inverse_clip(
    B: Array,
    tau: Array,
    f_min: Array,
    f_max: Array,
    weights: Array | None = None,
    force_weights: Array | None = None,
) -> AllocationResult:
    """Fossen's weighted pseudo-inverse f = H^-1 B^T (B H^-1 B^T)^+ tau, then clipped to the box.

    H = diag(force_weights) is Fossen's W (the actuators' metric); `weights` weigh tau's
    components as in `allocate` (they matter only where B is rank deficient).  With
    weights = None this is exactly Fossen's formula.  The reference: fast, but the clipped
    f is in general not the best bounded f."""
    B = np.asarray(B, dtype=float)
    tau = np.asarray(tau, dtype=float)
    m, n = B.shape
    lo, hi = _check_bounds(f_min, f_max, n)
    Bs, ts, w, h = _scaled(B, tau, weights, force_weights)
    f = h * (np.linalg.pinv(Bs) @ ts)
    return _result(B, tau, np.clip(f, lo, hi), lo, hi, w, "pinv_clip", False)


def allocate(
    B: Array,
    tau: Array,
    f_min: Array,
    f_max: Array,
    weights: Array | None = None,
    regularisation: float = DEFAULT_REGULARISATION,
    force_weights: Array | None = None,
    solver: str = "auto",
    polish: bool = True,
) -> AllocationResult:
    """Bounded weighted least squares: min |W^1/2 (B f - tau)|^2 + eps |H^1/2 f|^2, f in the box.

    weights: W's diagonal (m,) on tau's components; force_weights: H's diagonal (n,), the
    actuators' metric; regularisation: eps relative to |W^1/2 B H^-1/2|_F^2 (> 0: a
    unique f where B has a null space, and a strictly convex QP).  polish: then, with the
    variables at a bound held there, the others by the minimum-norm least-squares solution
    (the eps -> 0 limit: an exact demand is met to rounding, and the effort is the least),
    kept where it stays in the box and is no worse.  See the module docstring for what
    happens when tau is out of reach and when a solver fails."""
    B = np.asarray(B, dtype=float)
    tau = np.asarray(tau, dtype=float).reshape(-1)
    m, n = B.shape
    if tau.shape != (m,):
        raise ValueError(f"tau: expected {m} components, got {tau.shape}")
    if not regularisation > 0:
        raise ValueError(f"regularisation must be > 0, got {regularisation!r}")
    lo, hi = _check_bounds(f_min, f_max, n)
    Bs, ts, w, h = _scaled(B, tau, weights, force_weights)
    # In the scaled variable g = H^1/2 f: min |Bs g - ts|^2 + eps |g|^2, g in [lo, hi] / h.
    glo, ghi = lo / h, hi / h
    eps = regularisation_weight(Bs, regularisation)
    # For the solvers, whose tolerances are absolute: each variable over its bound's size, the
    # objective over its scale (the minimiser is the same).
    size = np.maximum(np.abs(glo), np.abs(ghi))
    size = np.where(np.isfinite(size) & (size > 0), size, 1.0)
    Bn = Bs * size
    c = np.sqrt(max(float(np.einsum("ij,ij->", Bn, Bn)), np.finfo(float).tiny))
    Bn, tn, reg = Bn / c, ts / c, eps * size**2 / c**2
    if solver != "auto" and solver not in SOLVERS:
        raise ValueError(f"solver must be 'auto' or one of {SOLVERS}, got {solver!r}")
    first = _installed_auto() if solver == "auto" else solver
    for k, name in enumerate(dict.fromkeys((first, "bvls"))):
        try:
            gn = _SOLVE[name](Bn, tn, reg, glo / size, ghi / size)
        except Exception:  # noqa: BLE001 - any solver failure falls through to the next
            continue
        if gn is None or not np.all(np.isfinite(gn)):
            continue
        g = np.clip(gn * size, glo, ghi)  # the solvers hold the box to their tolerance; make it exact
        if polish:
            g = _finish(Bs, ts, g, glo, ghi)
        return _result(B, tau, np.clip(h * g, lo, hi), lo, hi, w, name, k > 0)
    result = pseudo_inverse_clip(B, tau, lo, hi, weights, force_weights)
    return _result(B, tau, result.f, lo, hi, w, "pinv_clip", True)


def allocate_constraints(
    A: Array,
    M_inv: Array,
    B: Array,
    b_minus_A_a: Array,
    f_min: Array,
    f_max: Array,
    weights: Array | None = None,
    force_weights: Array | None = None,
    regularisation: float = DEFAULT_REGULARISATION,
    solver: str = "auto",
) -> AllocationResult:
    """The fundamental equation solved for actuator forces: A M^-1 B f = b - A a within bounds.

    A (m, 6) constraint rows, M_inv (6, 6), B (6, n) the actuators' force matrix, b - A a (m,)
    what the constraints ask of the control force.  f is the bounded least-squares solution,
    least in the metric H = diag(force_weights) (to eps: Udwadia-Kalaba's least M^-1-norm
    force becomes the least actuator effort).  The result's residual is per constraint row:
    nonzero where the actuators cannot act (a heave demand without heave actuator), or
    saturate.  weights (m,) weigh the constraint rows."""
    A = np.asarray(A, dtype=float)
    G = A @ np.asarray(M_inv, dtype=float) @ np.asarray(B, dtype=float)
    return allocate(G, b_minus_A_a, f_min, f_max, weights, regularisation, force_weights, solver)


# -- the solvers: each minimises |Bs g - ts|^2 + sum reg g^2 over glo <= g <= ghi -----------
def _solve_quadprog(Bs: Array, ts: Array, reg: Array, glo: Array, ghi: Array) -> Array:
    import quadprog

    n = Bs.shape[1]
    P = Bs.T @ Bs + np.diag(reg)
    q = Bs.T @ ts
    finite_lo, finite_hi = np.isfinite(glo), np.isfinite(ghi)
    eye = np.eye(n)
    C = np.hstack([eye[:, finite_lo], -eye[:, finite_hi]])
    b = np.concatenate([glo[finite_lo], -ghi[finite_hi]])
    return quadprog.solve_qp(P, q, C, b, 0)[0]


def _solve_daqp(Bs: Array, ts: Array, reg: Array, glo: Array, ghi: Array) -> Array | None:
    import daqp

    n = Bs.shape[1]
    P = Bs.T @ Bs + np.diag(reg)
    q = -(Bs.T @ ts)
    big = 1e30  # daqp's "no bound"
    x, _, exitflag, _ = daqp.solve(
        np.ascontiguousarray(P),
        np.ascontiguousarray(q),
        np.zeros((0, n)),
        np.where(np.isfinite(ghi), ghi, big),
        np.where(np.isfinite(glo), glo, -big),
        np.zeros(n, dtype=np.intc),
        primal_tol=1e-12,  # the default 1e-6 lets a bound be crossed by 1e-6 of its size
    )
    return np.asarray(x) if exitflag >= 1 else None


def _solve_osqp(Bs: Array, ts: Array, reg: Array, glo: Array, ghi: Array) -> Array | None:
    import osqp
    from scipy import sparse

    n = Bs.shape[1]
    P = sparse.csc_matrix(np.triu(Bs.T @ Bs + np.diag(reg)))
    solver = osqp.OSQP()
    solver.setup(
        P,
        -(Bs.T @ ts),
        sparse.identity(n, format="csc"),
        glo,
        ghi,
        verbose=False,
        eps_abs=1e-6,
        eps_rel=1e-8,
        polishing=False,  # polishing prints to stdout on every call
        max_iter=10000,
    )
    res = solver.solve(raise_error=False)
    return None if res.info.status_val not in (1, 2) else np.asarray(res.x)


def _stacked(Bs: Array, ts: Array, reg: Array) -> tuple[Array, Array]:
    n = Bs.shape[1]
    return np.vstack([Bs, np.diag(np.sqrt(reg))]), np.concatenate([ts, np.zeros(n)])


def _solve_bvls(Bs: Array, ts: Array, reg: Array, glo: Array, ghi: Array) -> Array | None:
    from scipy.optimize import lsq_linear  # here, not at import: scipy.optimize is 0.6 s of a node's start

    As, bs = _stacked(Bs, ts, reg)
    res = lsq_linear(As, bs, bounds=(glo, ghi), method="bvls", tol=1e-12)
    return res.x if res.status >= 0 else None


def _solve_trf(Bs: Array, ts: Array, reg: Array, glo: Array, ghi: Array) -> Array | None:
    from scipy.optimize import lsq_linear

    As, bs = _stacked(Bs, ts, reg)
    res = lsq_linear(As, bs, bounds=(glo, ghi), method="trf", tol=1e-12, lsmr_tol="auto")
    return res.x if res.status >= 0 else None


_SOLVE = {
    "quadprog": _solve_quadprog,
    "daqp": _solve_daqp,
    "osqp": _solve_osqp,
    "bvls": _solve_bvls,
    "trf": _solve_trf,
}


def _finish(Bs: Array, ts: Array, g: Array, glo: Array, ghi: Array) -> Array:
    """The eps -> 0 limit of the QP's g: polish, then refine if a descent direction is left.

    Polish: the variables at a bound held, the free ones by the minimum-norm least squares of
    the rest, kept where it stays in the box and is no worse.  Then the KKT conditions of
    min |Bs g - ts| over the box (the projected gradient ~ 0); if they fail, `_refine`."""
    tol = _BOUND_TOLERANCE * np.maximum(np.where(np.isfinite(ghi - glo), ghi - glo, 1.0), 1.0)
    at_lo, at_hi = g <= glo + tol, g >= ghi - tol
    free = ~(at_lo | at_hi)
    x = g
    if free.any():
        held = np.where(free, 0.0, g)
        trial = held.copy()
        trial[free] = np.linalg.lstsq(Bs[:, free], ts - Bs @ held, rcond=1e-12)[0]  # minimum norm (gelsd)
        if not ((trial < glo).any() or (trial > ghi).any()):
            r_trial, r_g = Bs @ trial - ts, Bs @ g - ts
            if r_trial @ r_trial <= (r_g @ r_g) * (1 + 2e-12) + 1e-300:
                x = trial
                if free.all():
                    return x  # the unconstrained minimum-norm least squares, inside the box
    grad = Bs.T @ (Bs @ x - ts)
    pg = np.where(at_lo, np.minimum(grad, 0.0), np.where(at_hi, np.maximum(grad, 0.0), grad))
    bts = Bs.T @ ts
    threshold = _KKT_TOLERANCE * max(float(np.sqrt(bts @ bts)), np.finfo(float).tiny)
    if float(np.max(np.abs(pg))) <= threshold:
        return x
    return _refine(Bs, ts, x, glo, ghi)  # eps chose another active set than eps -> 0


def _refine(Bs: Array, ts: Array, g: Array, glo: Array, ghi: Array) -> Array:
    """Bounded least squares of eps = 0 by an active-set iteration (Stark & Parker's BVLS, the
    Lawson-Hanson steps) started from g's active set: release the held variable whose gradient
    points most into the box, solve the free ones by minimum-norm least squares, step back to
    the first bound crossed and hold it; until no held variable wants to move."""
    n = len(g)
    span = np.where(np.isfinite(ghi - glo), ghi - glo, 1.0)
    tol = _BOUND_TOLERANCE * np.maximum(span, 1.0)
    bts = Bs.T @ ts
    threshold = _KKT_TOLERANCE * max(float(np.sqrt(bts @ bts)), np.finfo(float).tiny)
    x = g.copy()
    free = (x > glo + tol) & (x < ghi - tol)
    for _ in range(4 * n + 4):
        for _ in range(n + 1):  # least squares on the free set, stepping back into the box
            if not free.any():
                break
            z = x.copy()
            z[free] = np.linalg.lstsq(Bs[:, free], ts - Bs[:, ~free] @ x[~free], rcond=1e-12)[0]
            out = free & ((z < glo) | (z > ghi))
            if not out.any():
                x = z
                break
            d = z - x
            with np.errstate(divide="ignore", invalid="ignore"):
                room = np.where(d < 0, (glo - x) / d, np.where(d > 0, (ghi - x) / d, np.inf))
            alpha = float(np.clip(np.min(room[out]), 0.0, 1.0))
            x = np.clip(x + alpha * d, glo, ghi)
            free &= (x > glo + tol) & (x < ghi - tol)
        grad = Bs.T @ (Bs @ x - ts)
        want = np.where(~free & (x <= glo + tol), -grad, 0.0) + np.where(~free & (x >= ghi - tol), grad, 0.0)
        k = int(np.argmax(want))
        if want[k] <= threshold:
            break
        free[k] = True
    return x if np.linalg.norm(Bs @ x - ts) < np.linalg.norm(Bs @ g - ts) else g


@functools.cache
def _installed_auto() -> str:
    """The solver 'auto' means here: the first of _AUTO_ORDER that is importable."""
    for name in _AUTO_ORDER:
        if name in ("bvls", "trf") or importlib.util.find_spec(name) is not None:
            return name
    return "bvls"


def _result(
    B: Array, tau: Array, f: Array, lo: Array, hi: Array, w: Array, solver: str, fallback: bool
) -> AllocationResult:
    residual = B @ f - tau
    demand = float(np.linalg.norm(w * tau))
    exact = float(np.linalg.norm(w * residual)) <= EXACT_TOLERANCE * max(demand, 1.0)
    span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    tol = _BOUND_TOLERANCE * np.maximum(span, 1.0)
    saturated = (f <= lo + tol) | (f >= hi - tol)
    saturated &= lo < hi  # a fixed variable is not "saturated"
    return AllocationResult(
        f=f,
        residual=residual,
        saturated=saturated,
        exact=bool(exact),
        solver=solver,
        fallback=bool(fallback),
        demand_norm=demand,
    )
