"""The Udwadia-Kalaba fundamental equation: the constraint force Q^c (paper eqs. 34-35).

Q^c = M^1/2 B^+ (b - A a), B = A M^-1/2, a = M^-1 Q.  The pseudo-inverse B^+ is where
near-conflicting constraints show: with numpy's default cut-off (1e-15 sigma_max) a set
whose rows are nearly dependent (roll + path + surge + zero sway: the path row lies, up to
the roll and pitch, in the span of the u and v rows) has sigma_min / sigma_max ~ 1e-9 and
B^+ amplifies the demand by 1e9: |Q^c| = 4.7e12 N, the run explodes within 0.03 s.  Here

1. the rows are equilibrated first: each row of B and its entry of r = b - A a divided by
   the row's norm (a constraint's units and scale, h or 100 h, change nothing);
   sigma_min / sigma_max of the equilibrated B is then a unit-free conditioning, and
   "near-dependent" means two constraint normals (in the M^-1/2 metric) at an angle of
   about that many radians;
2. the equilibrated B is decomposed, B = U diag(sigma) V^T, and each singular direction is
   inverted with a singular-value-dependent damping (the singularity-robust inverse of
   Nakamura & Hanafusa 1986, damped only near the singularity as in Chiaverini 1997):
   sigma / (sigma^2 + lambda^2), lambda^2 = eps^2 - sigma^2 below eps = tolerance *
   sigma_max, 0 above.  That is 1 / sigma for sigma >= eps (the exact pseudo-inverse) and
   sigma / eps^2 below: continuous at eps, never more than 1 / eps, and zero for an exactly
   dependent row.

For well-conditioned sets (every sigma >= eps) the result is the exact Q^c of Gauss's
principle (A nu_dot = b, least Q^cT M^-1 Q^c), and a repeated constraint changes nothing;
conflicting ones get the least-squares compromise (in the equilibrated rows), never an
exception.  Below eps the constraints are no longer met exactly: the residual
|A nu_dot - b| and the conditioning are reported with every solution so a user sees it.
tolerance = 1e-2 (normals within about 0.6 deg) is measured on the set above, in-process
from the paper's start, 30 s: with 1e-3 the damped compromise lets the ship pitch until
sigma_min / sigma_max reaches 1e-2, above that tolerance, and the path is then met through
heave and pitch: |Q^c| 1.1e9 N, z = -16 m; with 1e-2 sigma_min / sigma_max stays below
1e-4, |Q^c| <= 2.7e4 N, |z| <= 0.06 m, |theta| <= 2.2e-4 rad (3e-2: 1.7e4 N, 7 mm).  The
sailing sets (roll, path, heading, speed) have sigma_min / sigma_max >= 0.77, untouched.

Compiled, batch-first (ship_controller.jit): `_constraint_force` is the formula for one
ship, `batch_constraint_force` runs it over a leading axis of N ships, and ConstraintForce
is the wrapper (one ship: solve; N ships: solve_batch).  The SVD is a one-sided Jacobi SVD
of the equilibrated rows (_row_jacobi_svd), which replaced LAPACK's gesdd (numba's
np.linalg.svd): 2.5 -> 0.2 us for two rows, 6.2 -> 1.5-1.9 us for four, measured side by side
here; x the same to 2e-14 relative where sigma_min / sigma_max > 1e-2, to 2e-10 for
near-dependent rows, whose small singular values gesdd gives only to eps sigma_max.  A
non-finite B (numpy raised LinAlgError) gives a NaN force and conditioning instead of an
exception, so one diverging ship of a batch stops no other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ship_plant.dynamics import _matvec6
from ship_plant.kinematics import Array

from .jit import kernel

DEFAULT_TOLERANCE = 1e-2  # sigma_min / sigma_max of the equilibrated rows below which directions are damped

# Layout of one ship's mass matrices in `mass` (K, 4, 6, 6) (pack_mass): K = 1 for all ships or K = N.
MASS, MASS_INV, MASS_HALF, MASS_INV_HALF = 0, 1, 2, 3


def matrix_square_roots(M: Array) -> tuple[Array, Array]:
    """(M^1/2, M^-1/2) of a symmetric positive definite M, by eigh (once, at construction)."""
    eigenvalues, vectors = np.linalg.eigh(0.5 * (M + M.T))
    if not np.all(eigenvalues > 0):
        raise ValueError("the mass matrix must be symmetric positive definite")
    root = np.sqrt(eigenvalues)
    return (vectors * root) @ vectors.T, (vectors / root) @ vectors.T


def pack_mass(M: Array) -> Array:
    """(4, 6, 6): M, M^-1, M^1/2, M^-1/2 of one mass matrix; stack for a mass per ship."""
    M = np.array(M, dtype=float)
    half, inv_half = matrix_square_roots(M)
    return np.ascontiguousarray(np.stack([M, np.linalg.inv(M), half, inv_half]))


# ---- per-ship formulas (compiled) --------------------------------------------------------


@kernel
def _damped_inverse_gain(sigma, threshold):
    """sigma / (sigma^2 + lambda^2), lambda^2 = max(threshold^2 - sigma^2, 0): 1 / sigma at and
    above the threshold, sigma / threshold^2 below."""
    if sigma >= threshold:
        return 1.0 / sigma
    return sigma / (threshold * threshold)


@kernel
def _robust_least_squares(B, r, tolerance, x):
    """x (n,) = B^# r with equilibrated rows and the damped inverse; returns sigma_min / sigma_max.

    B (m, n), r (m,).  The conditioning is 0 for m > n rows (dependent by count) and for B = 0.
    """
    m, n = B.shape
    Be = np.empty((m, n))
    re = np.empty(m)
    finite = True
    for i in range(m):  # equilibrate: D B, D r, D = diag(1 / |row of B|); zero rows stay zero
        s = 0.0
        for j in range(n):
            s += B[i, j] * B[i, j]
        norm = math.sqrt(s)
        scale = 1.0 / norm if norm > 0 else 0.0
        for j in range(n):
            Be[i, j] = B[i, j] * scale
            finite = finite and math.isfinite(Be[i, j])
        re[i] = r[i] * scale
    if not finite:
        x[:] = np.nan
        return np.nan
    U = np.empty((m, m))
    sigma = np.empty(m)
    _row_jacobi_svd(Be, U, sigma)  # Be now holds the rows sigma_c v_c^T
    sigma_max, sigma_min = 0.0, np.inf
    for c in range(m):
        sigma_max = max(sigma_max, sigma[c])
        sigma_min = min(sigma_min, sigma[c])
    x[:] = 0.0
    if sigma_max == 0.0:
        return 0.0
    threshold = tolerance * sigma_max
    for c in range(m):  # x = V diag(gains) U^T re, v_c = (row c of Be) / sigma_c
        if sigma[c] == 0.0:  # an exactly dependent (or zero) row: gain 0
            continue
        ur = 0.0
        for i in range(m):
            ur += U[i, c] * re[i]
        w = _damped_inverse_gain(sigma[c], threshold) * ur / sigma[c]
        for j in range(n):
            x[j] += Be[c, j] * w
    return sigma_min / sigma_max if m <= n else 0.0


JACOBI_SWEEPS = 30  # at most; two rows converge in one rotation, four in 3-4 sweeps
JACOBI_TOLERANCE = 1e-15  # rows i, j count as orthogonal when |w_i . w_j| <= this |w_i| |w_j|


@kernel
def _row_jacobi_svd(W, U, sigma):
    """One-sided (Hestenes) Jacobi SVD of W (m, n) by rotating its rows: W = U diag(sigma) V^T.

    On return the rows of W are orthogonal, row c = sigma_c v_c^T, U (m, m) orthogonal and
    sigma (m,) the row norms (unsorted; m - n of them zero for m > n).  Each rotation makes
    two rows orthogonal (Golub & Van Loan, Matrix Computations, 4th ed., 8.6.4); no workspace
    and no copies, so for the few rows of a constraint set it is 4-12x faster than gesdd
    (module docstring), and its small singular values are accurate relative to themselves.
    """
    m, n = W.shape
    for i in range(m):
        for j in range(m):
            U[i, j] = 1.0 if i == j else 0.0
    for _ in range(JACOBI_SWEEPS):
        rotated = False
        for i in range(m - 1):
            for j in range(i + 1, m):
                alpha, beta, gamma = 0.0, 0.0, 0.0
                for k in range(n):
                    alpha += W[i, k] * W[i, k]
                    beta += W[j, k] * W[j, k]
                    gamma += W[i, k] * W[j, k]
                if gamma == 0.0 or abs(gamma) <= JACOBI_TOLERANCE * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for k in range(n):
                    wi, wj = W[i, k], W[j, k]
                    W[i, k] = c * wi - s * wj
                    W[j, k] = s * wi + c * wj
                for k in range(m):
                    ui, uj = U[k, i], U[k, j]
                    U[k, i] = c * ui - s * uj
                    U[k, j] = s * ui + c * uj
        if not rotated:
            break
    for c in range(m):
        s2 = 0.0
        for k in range(n):
            s2 += W[c, k] * W[c, k]
        sigma[c] = math.sqrt(s2)


@kernel
def _residual(M_inv, A, b, Q, Qc, out):
    """out (m,) = A nu_dot - b with nu_dot = M^-1 (Q + Q^c): zero when the constraints are met."""
    m = A.shape[0]
    f = np.empty(6)
    nu_dot = np.empty(6)
    for j in range(6):
        f[j] = Q[j] + Qc[j]
    _matvec6(M_inv, f, nu_dot)
    for i in range(m):
        s = 0.0
        for j in range(6):
            s += A[i, j] * nu_dot[j]
        out[i] = s - b[i]


@kernel
def _constraint_force(mass, A, b, Q, tolerance, out):
    """out (6,) = Q^c = M^1/2 (A M^-1/2)^# (b - A M^-1 Q) of one ship; returns (conditioning, |residual|).

    mass (4, 6, 6) of pack_mass, A (m, 6), b (m,), Q (6,).
    """
    m = A.shape[0]
    a = np.empty(6)
    _matvec6(mass[MASS_INV], Q, a)
    B = np.empty((m, 6))
    r = np.empty(m)
    inv_half = mass[MASS_INV_HALF]
    for i in range(m):
        s = 0.0
        for j in range(6):
            s += A[i, j] * a[j]
            acc = 0.0
            for k in range(6):
                acc += A[i, k] * inv_half[k, j]
            B[i, j] = acc
        r[i] = b[i] - s
    x = np.empty(6)
    conditioning = _robust_least_squares(B, r, tolerance, x)
    _matvec6(mass[MASS_HALF], x, out)
    _residual(mass[MASS_INV], A, b, Q, out, r)
    s = 0.0
    for i in range(m):
        s += r[i] * r[i]
    return conditioning, math.sqrt(s)


# ---- batch kernels: a leading axis of N ships ---------------------------------------------


@kernel
def batch_constraint_force(mass, A, b, Q, tolerance):
    """(K, 4, 6, 6), (N, m, 6), (N, m), (N, 6), float -> (N, 6) Q^c and (N, 2) [conditioning, residual].

    mass: pack_mass rows, K = 1 for all ships or K = N.
    """
    n = A.shape[0]
    force = np.empty((n, 6))
    info = np.empty((n, 2))
    for i in range(n):
        c, res = _constraint_force(mass[i if mass.shape[0] > 1 else 0], A[i], b[i], Q[i], tolerance, force[i])
        info[i, 0] = c
        info[i, 1] = res
    return force, info


@kernel
def batch_residual(mass, A, b, Q, Qc):
    """(K, 4, 6, 6), (N, m, 6), (N, m), (N, 6), (N, 6) -> (N, m) A nu_dot - b."""
    n, m = A.shape[0], A.shape[1]
    out = np.empty((n, m))
    for i in range(n):
        _residual(mass[i if mass.shape[0] > 1 else 0][MASS_INV], A[i], b[i], Q[i], Qc[i], out[i])
    return out


# ---- the wrapper ------------------------------------------------------------------------------


@dataclass
class ConstraintSolution:
    """One ship (solve): a (6,) force and scalars; N ships (solve_batch): (N, 6) and (N,) arrays."""

    force: Array  # Q^c
    conditioning: float | Array  # sigma_min / sigma_max of the equilibrated A M^-1/2 (1: orthogonal rows)
    residual: float | Array  # |A nu_dot - b| with nu_dot = M^-1 (Q + Q^c): 0 when every constraint is met
    damped: (
        bool | Array
    )  # some direction had sigma < tolerance sigma_max: the constraints are near-conflicting


def _c(a, ndim: int) -> Array:
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.ndim != ndim:
        raise ValueError(f"expected an array of {ndim} dimensions, got shape {a.shape}")
    return a


class ConstraintForce:
    """Q^c = M^1/2 (A M^-1/2)^# (b - A a), a = M^-1 Q, for a constant mass matrix M.

    (.)^# is the pseudo-inverse, with damping of the singular directions below `tolerance`
    (module docstring).  Q^c is the force of least Q^cT M^-1 Q^c for which A nu_dot = b holds
    (Gauss's principle) whenever the constraints are not near-conflicting.
    `mass` (1, 4, 6, 6) is what the kernels take (pack_mass).
    """

    def __init__(self, M: Array, tolerance: float = DEFAULT_TOLERANCE) -> None:
        if not 0.0 < tolerance < 1.0:
            raise ValueError(f"tolerance must be in (0, 1), got {tolerance}")
        self.mass = pack_mass(M)[None]
        self.M, self.M_inv, self.M_half, self.M_inv_half = (self.mass[0, j] for j in range(4))
        self.tolerance = float(tolerance)

    def solve(self, A: Array, b: Array, Q: Array) -> ConstraintSolution:
        """One ship: A (m, 6), b (m,), Q (6,)."""
        s = self.solve_batch(np.asarray(A)[None], np.asarray(b)[None], np.asarray(Q)[None])
        return ConstraintSolution(
            s.force[0], float(s.conditioning[0]), float(s.residual[0]), bool(s.damped[0])
        )

    def solve_batch(self, A: Array, b: Array, Q: Array) -> ConstraintSolution:
        """N ships: A (N, m, 6), b (N, m), Q (N, 6) -> force (N, 6), conditioning, residual, damped (N,)."""
        force, info = batch_constraint_force(self.mass, _c(A, 3), _c(b, 2), _c(Q, 2), self.tolerance)
        return ConstraintSolution(force, info[:, 0], info[:, 1], info[:, 0] < self.tolerance)

    def __call__(self, A: Array, b: Array, Q: Array) -> Array:
        return self.solve(A, b, Q).force

    def residual(self, A: Array, b: Array, Q: Array, Qc: Array) -> Array:
        """A nu_dot - b with nu_dot = M^-1 (Q + Q^c): zero when the constraints are met (one ship)."""
        A = np.asarray(A)
        return batch_residual(
            self.mass,
            _c(A[None], 3),
            _c(np.asarray(b)[None], 2),
            _c(np.asarray(Q)[None], 2),
            _c(np.asarray(Qc)[None], 2),
        )[0]
