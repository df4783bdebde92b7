"""6-DOF Fossen dynamics: M nu_dot + C(nu) nu + D(nu) nu + g(eta) = tau (paper eq. 4).

State vector x (13): position in NED (3), unit quaternion body -> NED [w, x, y, z] (4),
body velocity nu (6).  Integrating the quaternion avoids the Euler-rate singularity
at theta = +-90 deg; Euler angles are computed for whoever needs them.

The hot path is compiled (numba, cached on disk: ship_plant.jit) and batch-first:
batch_model_forces, batch_acceleration and batch_state_derivative take a leading axis of N
ships, with the model's constants packed in `params` (M, PARAMETER_SIZE), M = 1 (one model
for all N) or M = N (a model per ship, as a robustness sweep needs).  ShipModel packs them
(ShipModel.params, shape (1, PARAMETER_SIZE)) and its methods are the thin wrappers for one
ship that the plant and controller call.  coriolis_rigid_body and m2c (the matrices) stay
numpy: they are the reference forms the hot path's cross products are tested against.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .jit import kernel
from .kinematics import Array, _quaternion_rate, _rotation, euler_to_quaternion, skew
from .vessel import VesselParameters

STATE_SIZE = 13

# Layout of one row of `params` (see pack_parameters).
P_M_INV = 0  # (6, 6) inverse of the actual mass matrix (1 + dM) M, row-major
P_MASS = 36  # rigid-body mass m
P_R_G = 37  # (3,) centre of gravity from CO
P_I_O = 40  # (3, 3) inertia about CO
P_M_A = 49  # (6, 6) added mass, symmetrised
P_LINEAR = 85  # (6,) linear damping magnitudes
P_QUADRATIC = 91  # (6,) quadratic damping magnitudes
P_STIFFNESS = 97  # (3,) restoring stiffness: heave, roll, pitch
P_CURRENT = 100  # (3,) current in NED, m/s
P_FORCE_SCALE = 103  # 1 + dQ
PARAMETER_SIZE = 104


def m2c(M: Array, nu: Array) -> Array:
    """Fossen's m2c: a skew-symmetric C(nu) for the 6x6 mass matrix M (Fossen 2021 eq. 3.46)."""
    M = 0.5 * (M + M.T)
    nu1, nu2 = nu[:3], nu[3:]
    dT_dnu1 = M[:3, :3] @ nu1 + M[:3, 3:] @ nu2
    dT_dnu2 = M[3:, :3] @ nu1 + M[3:, 3:] @ nu2
    C = np.zeros((6, 6))
    C[:3, 3:] = -skew(dT_dnu1)
    C[3:, :3] = -skew(dT_dnu1)
    C[3:, 3:] = -skew(dT_dnu2)
    return C


def coriolis_rigid_body(mass: float, r_g: Array, inertia_origin: Array, nu: Array) -> Array:
    """C_RB(nu) in the vector form of MATH.md (I_o about CO), skew-symmetric."""
    S1, S2 = skew(nu[:3]), skew(nu[3:])
    Sg = skew(r_g)
    C = np.zeros((6, 6))
    C[:3, 3:] = -mass * S1 - mass * S2 @ Sg
    C[3:, :3] = -mass * S1 + mass * Sg @ S2
    C[3:, 3:] = -skew(inertia_origin @ nu[3:])
    return C


# ---- per-ship formulas (compiled) --------------------------------------------------------
# The kernels write into preallocated arrays (out, work): a small array allocated per call
# costs more than the arithmetic here.


@kernel
def _cross(a, b):
    """a x b of two 3-sequences (arrays or tuples), as a tuple."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@kernel
def _matvec3(M, v):
    """M v for a 3x3 M, as a tuple."""
    return (
        M[0, 0] * v[0] + M[0, 1] * v[1] + M[0, 2] * v[2],
        M[1, 0] * v[0] + M[1, 1] * v[1] + M[1, 2] * v[2],
        M[2, 0] * v[0] + M[2, 1] * v[1] + M[2, 2] * v[2],
    )


@kernel
def _matvec6(M, v, out):
    """out = M v for a 6x6 M, summed in column order."""
    for r in range(6):
        s = 0.0
        for c in range(6):
            s += M[r, c] * v[c]
        out[r] = s


@kernel
def _coriolis_rigid_body_force(mass, r_g, inertia_origin, nu, out):
    """out = C_RB(nu) nu of coriolis_rigid_body, in cross products (the hot path)."""
    v, w = (nu[0], nu[1], nu[2]), (nu[3], nu[4], nu[5])
    w_x_v = _cross(w, v)
    w_x_rg_x_w = _cross(w, _cross(r_g, w))
    rg_x_w_x_v = _cross(r_g, w_x_v)
    iw_x_w = _cross(_matvec3(inertia_origin, w), w)
    for j in range(3):
        out[j] = mass * (w_x_v[j] - w_x_rg_x_w[j])
        out[3 + j] = mass * rg_x_w_x_v[j] - iw_x_w[j]


@kernel
def _m2c_force(M, nu, out):
    """out = m2c(M, nu) nu in cross products, for a symmetric M (the hot path); out != nu."""
    _matvec6(M, nu, out)
    a1, a2 = (out[0], out[1], out[2]), (out[3], out[4], out[5])
    top = _cross(a1, (nu[3], nu[4], nu[5]))
    b1 = _cross(a1, (nu[0], nu[1], nu[2]))
    b2 = _cross(a2, (nu[3], nu[4], nu[5]))
    for j in range(3):
        out[j] = -top[j]
        out[3 + j] = -b1[j] - b2[j]


@kernel
def _damping_force(linear, quadratic, nu_r, out):
    """out = D(nu_r) nu_r with D = D_l + D_n(nu_r), diagonal (eqs. 11-14); magnitudes >= 0."""
    for j in range(6):
        out[j] = (linear[j] + quadratic[j] * abs(nu_r[j])) * nu_r[j]


@kernel
def _restoring_force(stiffness, z, R, out):
    """out = g(eta): hydrostatic restoring forces in the body frame (MATH.md).

    Heave: the vertical spring rho g A_wp z acts along NED z and is rotated into the
    body.  Roll and pitch: metacentric moments rho g nabla GM sin(angle), written with
    the entries of R (R[2,1] = cos(theta) sin(phi), R[2,0] = -sin(theta)).
    """
    k_heave, k_roll, k_pitch = stiffness[0], stiffness[1], stiffness[2]
    for c in range(3):
        out[c] = R[2, c] * (k_heave * z)  # R^T [0, 0, k z]
    out[3] = k_roll * R[2, 1]
    out[4] = -k_pitch * R[2, 0]
    out[5] = 0.0


WORK_SIZE = 27  # scratch of one ship: R (9), two 6-vectors, nu_r (6)


@kernel
def _model_forces(p, position, R, nu, Q, work):
    """Q = -(C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta)) + M_A nu_c_dot of one ship."""
    M_A = p[P_M_A : P_M_A + 36].reshape((6, 6))
    term, nu_r = work[9:15], work[21:27]
    current = p[P_CURRENT : P_CURRENT + 3]
    nu_c_lin = (  # R^T nu_c
        R[0, 0] * current[0] + R[1, 0] * current[1] + R[2, 0] * current[2],
        R[0, 1] * current[0] + R[1, 1] * current[1] + R[2, 1] * current[2],
        R[0, 2] * current[0] + R[1, 2] * current[1] + R[2, 2] * current[2],
    )
    for j in range(3):
        nu_r[j] = nu[j] - nu_c_lin[j]
        nu_r[3 + j] = nu[3 + j]
    # nu_c is constant in NED, so in the body d/dt nu_c = -omega x nu_c.
    w_x_c = _cross((nu[3], nu[4], nu[5]), nu_c_lin)
    for j in range(3):
        term[j] = -w_x_c[j]
        term[3 + j] = 0.0
    _matvec6(M_A, term, Q)
    _coriolis_rigid_body_force(
        p[P_MASS], p[P_R_G : P_R_G + 3], p[P_I_O : P_I_O + 9].reshape((3, 3)), nu, term
    )
    for j in range(6):
        Q[j] -= term[j]
    _m2c_force(M_A, nu_r, term)
    for j in range(6):
        Q[j] -= term[j]
    _damping_force(p[P_LINEAR : P_LINEAR + 6], p[P_QUADRATIC : P_QUADRATIC + 6], nu_r, term)
    for j in range(6):
        Q[j] -= term[j]
    _restoring_force(p[P_STIFFNESS : P_STIFFNESS + 3], position[2], R, term)
    for j in range(6):
        Q[j] -= term[j]


@kernel
def _acceleration(p, position, R, nu, tau, out, work):
    """out = nu_dot = M_a^-1 ((1 + dQ) Q + tau) of one ship."""
    Q = work[15:21]
    _model_forces(p, position, R, nu, Q, work)
    for j in range(6):
        Q[j] = p[P_FORCE_SCALE] * Q[j] + tau[j]
    _matvec6(p[P_M_INV : P_M_INV + 36].reshape((6, 6)), Q, out)


@kernel
def _state_derivative(p, x, tau, out, work):
    """out = x_dot of one 13-state [position, quaternion, nu] under body wrench tau."""
    R = work[:9].reshape((3, 3))
    _rotation(x[3:7], R)
    nu = x[7:]
    for r in range(3):
        out[r] = R[r, 0] * nu[0] + R[r, 1] * nu[1] + R[r, 2] * nu[2]
    _quaternion_rate(x[3:7], nu[3:], out[3:7])
    _acceleration(p, x[:3], R, nu, tau, out[7:], work)


# ---- one ship, from Python (the tests compare them with the matrix forms) ---------------


def cross(a: ArrayLike, b: ArrayLike) -> Array:
    """a x b for one pair of 3-vectors."""
    return np.array(_cross(np.asarray(a, dtype=float), np.asarray(b, dtype=float)))


def coriolis_rigid_body_force(mass: float, r_g: Array, inertia_origin: Array, nu: Array) -> Array:
    """C_RB(nu) nu of coriolis_rigid_body, in cross products (the hot path's formula)."""
    out = np.empty(6)
    _coriolis_rigid_body_force(
        float(mass), _vector(r_g), np.ascontiguousarray(inertia_origin, float), _vector(nu), out
    )
    return out


def m2c_force(M: Array, nu: Array) -> Array:
    """m2c(M, nu) nu in cross products, for a symmetric M (the hot path's formula)."""
    out = np.empty(6)
    _m2c_force(np.ascontiguousarray(M, float), _vector(nu), out)
    return out


def damping_force(linear: Array, quadratic: Array, nu_r: Array) -> Array:
    """D(nu_r) nu_r with D = D_l + D_n(nu_r), diagonal (eqs. 11-14); magnitudes >= 0."""
    out = np.empty(6)
    _damping_force(_vector(linear), _vector(quadratic), _vector(nu_r), out)
    return out


def restoring_force(stiffness: Array, z: float, R: Array) -> Array:
    """g(eta): hydrostatic restoring forces in the body frame (_restoring_force)."""
    out = np.empty(6)
    _restoring_force(_vector(stiffness), float(z), np.ascontiguousarray(R, float), out)
    return out


def _vector(a: ArrayLike) -> Array:
    return np.ascontiguousarray(a, dtype=np.float64)


# ---- batch kernels: a leading axis of N ships ---------------------------------------------


@kernel
def batch_model_forces(params, position, R, nu):
    """(M, P), (N, 3), (N, 3, 3), (N, 6) -> (N, 6) nominal model forces Q (M = 1 or N)."""
    n = nu.shape[0]
    out = np.empty((n, 6))
    work = np.empty(WORK_SIZE)
    for i in range(n):
        _model_forces(params[i if params.shape[0] > 1 else 0], position[i], R[i], nu[i], out[i], work)
    return out


@kernel
def batch_acceleration(params, position, R, nu, tau):
    """(M, P), (N, 3), (N, 3, 3), (N, 6), (N, 6) -> (N, 6) nu_dot of the actual ship."""
    n = nu.shape[0]
    out = np.empty((n, 6))
    work = np.empty(WORK_SIZE)
    for i in range(n):
        _acceleration(params[i if params.shape[0] > 1 else 0], position[i], R[i], nu[i], tau[i], out[i], work)
    return out


@kernel
def batch_state_derivative(params, x, tau):
    """(M, P), (N, 13), (N, 6) -> (N, 13) state derivatives."""
    n = x.shape[0]
    out = np.empty((n, STATE_SIZE))
    work = np.empty(WORK_SIZE)
    for i in range(n):
        _state_derivative(params[i if params.shape[0] > 1 else 0], x[i], tau[i], out[i], work)
    return out


def pack_parameters(
    vessel: VesselParameters,
    mass_uncertainty: float = 0.0,
    force_uncertainty: float = 0.0,
    current_ned: ArrayLike = (0.0, 0.0, 0.0),
) -> Array:
    """One row of `params` (PARAMETER_SIZE,) for the batch kernels; stack rows for N models."""
    p = np.empty(PARAMETER_SIZE)
    p[P_M_INV : P_M_INV + 36] = np.linalg.inv((1.0 + mass_uncertainty) * vessel.mass_matrix).ravel()
    p[P_MASS] = vessel.mass
    p[P_R_G : P_R_G + 3] = vessel.center_of_gravity
    p[P_I_O : P_I_O + 9] = np.asarray(vessel.inertia_origin, dtype=float).ravel()
    p[P_M_A : P_M_A + 36] = (0.5 * (vessel.added_mass_matrix + vessel.added_mass_matrix.T)).ravel()
    p[P_LINEAR : P_LINEAR + 6] = vessel.linear_damping
    p[P_QUADRATIC : P_QUADRATIC + 6] = vessel.quadratic_damping
    p[P_STIFFNESS : P_STIFFNESS + 3] = vessel.restoring_stiffness
    p[P_CURRENT : P_CURRENT + 3] = np.asarray(current_ned, dtype=float).reshape(3)
    p[P_FORCE_SCALE] = 1.0 + force_uncertainty
    return p


def _one(a: ArrayLike, width: int) -> Array:
    return np.ascontiguousarray(a, dtype=np.float64).reshape(1, width)


@dataclass
class ShipModel:
    """The ship's equations of motion, optionally as the 'actual' uncertain system.

    mass_uncertainty and force_uncertainty are the paper's deltaM and deltaQ as fractions:
    the actual ship has M_a = (1 + mass_uncertainty) M and model forces
    Q_a = (1 + force_uncertainty) Q, Q = -(C(nu) nu + D(nu_r) nu_r + g(eta)), while an
    applied wrench tau (control, disturbance) is applied as is.
    current_ned is a constant, irrotational water current [m/s] in NED; it enters the
    added-mass Coriolis and damping terms through nu_r = nu - nu_c.
    The methods are the one-ship wrappers of the batch kernels; `params` (1, PARAMETER_SIZE)
    is what the kernels take (packed at construction: build a new model to change it).
    The first ShipModel of a process compiles or loads the kernels (warm_up).
    """

    vessel: VesselParameters
    mass_uncertainty: float = 0.0
    force_uncertainty: float = 0.0
    current_ned: Array = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        if not self.mass_uncertainty > -1.0:
            raise ValueError(f"mass_uncertainty must be > -1, got {self.mass_uncertainty}")
        self.current_ned = np.asarray(self.current_ned, dtype=float).reshape(3)
        self.M = (1.0 + self.mass_uncertainty) * self.vessel.mass_matrix
        self.M_inv = np.linalg.inv(self.M)
        self.params = pack_parameters(
            self.vessel, self.mass_uncertainty, self.force_uncertainty, self.current_ned
        ).reshape(1, PARAMETER_SIZE)
        warm_up(self)

    def model_forces(self, position: Array, R: Array, nu: Array) -> Array:
        """Q = -(C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta)) + M_A nu_c_dot, nominal."""
        return batch_model_forces(self.params, _one(position, 3), _one(R, 9).reshape(1, 3, 3), _one(nu, 6))[0]

    def acceleration(self, position: Array, R: Array, nu: Array, tau: Array) -> Array:
        """nu_dot = M_a^-1 ((1 + dQ) Q + tau)."""
        return batch_acceleration(
            self.params, _one(position, 3), _one(R, 9).reshape(1, 3, 3), _one(nu, 6), _one(tau, 6)
        )[0]

    def state_derivative(self, x: Array, tau: Array) -> Array:
        """x_dot for the 13-state [position, quaternion, nu] under body wrench tau."""
        return batch_state_derivative(self.params, _one(x, STATE_SIZE), _one(tau, 6))[0]


_warm = False


def warm_up(model: ShipModel) -> None:
    """Compile (the first process ever) or load (every later one) the kernels of one ship.

    Once per process, from ShipModel(): so a node pays it while it starts, not at its first
    step, which its peers wait for (compiling takes seconds; loading, a fraction of one).
    The integrator's kernels are warmed by ship_plant.integration.warm_up (the plant node's).
    """
    global _warm
    if _warm:
        return
    _warm = True
    x = make_state(np.zeros(6), np.zeros(6))
    R = np.eye(3)
    model.model_forces(x[:3], R, x[7:])
    model.acceleration(x[:3], R, x[7:], np.zeros(6))
    model.state_derivative(x, np.zeros(6))


def make_state(eta: ArrayLike, nu: ArrayLike) -> Array:
    """13-state from eta = [x, y, z, phi, theta, psi] and nu."""
    eta = np.asarray(eta, dtype=float)
    return np.concatenate([eta[:3], euler_to_quaternion(*eta[3:]), np.asarray(nu, dtype=float)])


def kinetic_energy(M: Array, nu: Array) -> float:
    """1/2 nu^T M nu."""
    return 0.5 * float(nu @ M @ nu)
