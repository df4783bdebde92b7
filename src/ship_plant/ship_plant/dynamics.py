"""6-DOF Fossen dynamics: M nu_dot + C(nu) nu + D(nu) nu + g(eta) = tau (paper eq. 4).

State vector x (13): position in NED (3), unit quaternion body -> NED [w, x, y, z] (4),
body velocity nu (6).  Integrating the quaternion avoids the Euler-rate singularity
at theta = +-90 deg; Euler angles are computed for whoever needs them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .kinematics import Array, euler_to_quaternion, quaternion_rate, quaternion_to_rotation, skew
from .vessel import VesselParameters

STATE_SIZE = 13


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


def cross(a: Array, b: Array) -> Array:
    """a x b for one pair of 3-vectors (np.cross costs several times more for one pair)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def coriolis_rigid_body_force(mass: float, r_g: Array, inertia_origin: Array, nu: Array) -> Array:
    """C_RB(nu) nu of coriolis_rigid_body, in cross products (the hot path)."""
    v, w = nu[:3], nu[3:]
    w_x_v = cross(w, v)
    top = mass * (w_x_v - cross(w, cross(r_g, w)))
    bottom = mass * cross(r_g, w_x_v) - cross(inertia_origin @ w, w)
    return np.concatenate([top, bottom])


def m2c_force(M: Array, nu: Array) -> Array:
    """m2c(M, nu) nu in cross products, for a symmetric M (the hot path)."""
    a = M @ nu
    top = -cross(a[:3], nu[3:])
    bottom = -cross(a[:3], nu[:3]) - cross(a[3:], nu[3:])
    return np.concatenate([top, bottom])


def damping_force(linear: Array, quadratic: Array, nu_r: Array) -> Array:
    """D(nu_r) nu_r with D = D_l + D_n(nu_r), diagonal (eqs. 11-14); magnitudes >= 0."""
    return (linear + quadratic * np.abs(nu_r)) * nu_r


def restoring_force(stiffness: Array, z: float, R: Array) -> Array:
    """g(eta): hydrostatic restoring forces in the body frame (MATH.md).

    Heave: the vertical spring rho g A_wp z acts along NED z and is rotated into the
    body.  Roll and pitch: metacentric moments rho g nabla GM sin(angle), written with
    the entries of R (R[2,1] = cos(theta) sin(phi), R[2,0] = -sin(theta)).
    """
    k_heave, k_roll, k_pitch = stiffness
    g = np.zeros(6)
    g[:3] = R[2, :] * (k_heave * z)  # R^T [0, 0, k z]
    g[3] = k_roll * R[2, 1]
    g[4] = -k_pitch * R[2, 0]
    return g


@dataclass
class ShipModel:
    """The ship's equations of motion, optionally as the 'actual' uncertain system.

    mass_uncertainty and force_uncertainty are the paper's deltaM and deltaQ as fractions:
    the actual ship has M_a = (1 + mass_uncertainty) M and model forces
    Q_a = (1 + force_uncertainty) Q, Q = -(C(nu) nu + D(nu_r) nu_r + g(eta)), while an
    applied wrench tau (control, disturbance) is applied as is.
    current_ned is a constant, irrotational water current [m/s] in NED; it enters the
    added-mass Coriolis and damping terms through nu_r = nu - nu_c.
    """

    vessel: VesselParameters
    mass_uncertainty: float = 0.0
    force_uncertainty: float = 0.0
    current_ned: Array = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        if not self.mass_uncertainty > -1.0:
            raise ValueError(f"mass_uncertainty must be > -1, got {self.mass_uncertainty}")
        self.current_ned = np.asarray(self.current_ned, dtype=float).reshape(3)
        v = self.vessel
        self.M = (1.0 + self.mass_uncertainty) * v.mass_matrix
        self.M_inv = np.linalg.inv(self.M)
        self._m, self._r_g, self._I_o = v.mass, v.center_of_gravity, v.inertia_origin
        self._M_A = 0.5 * (v.added_mass_matrix + v.added_mass_matrix.T)
        self._has_current = bool(np.any(self.current_ned))

    def model_forces(self, position: Array, R: Array, nu: Array) -> Array:
        """Q = -(C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta)) + M_A nu_c_dot, nominal."""
        v = self.vessel
        nu_r = nu
        Q = np.zeros(6)
        if self._has_current:
            nu_c_lin = R.T @ self.current_ned
            nu_r = nu - np.concatenate([nu_c_lin, np.zeros(3)])
            # nu_c is constant in NED, so in the body d/dt nu_c = -omega x nu_c.
            nu_c_dot = np.concatenate([-cross(nu[3:], nu_c_lin), np.zeros(3)])
            Q += self._M_A @ nu_c_dot
        Q -= coriolis_rigid_body_force(self._m, self._r_g, self._I_o, nu)
        Q -= m2c_force(self._M_A, nu_r)
        Q -= damping_force(v.linear_damping, v.quadratic_damping, nu_r)
        Q -= restoring_force(v.restoring_stiffness, position[2], R)
        return Q

    def acceleration(self, position: Array, R: Array, nu: Array, tau: Array) -> Array:
        """nu_dot = M_a^-1 ((1 + dQ) Q + tau)."""
        Q = self.model_forces(position, R, nu)
        return self.M_inv @ ((1.0 + self.force_uncertainty) * Q + tau)

    def state_derivative(self, x: Array, tau: Array) -> Array:
        """x_dot for the 13-state [position, quaternion, nu] under body wrench tau."""
        quat, nu = x[3:7], x[7:]
        R = quaternion_to_rotation(quat)
        xdot = np.empty(STATE_SIZE)
        xdot[:3] = R @ nu[:3]
        xdot[3:7] = quaternion_rate(quat, nu[3:])
        xdot[7:] = self.acceleration(x[:3], R, nu, tau)
        return xdot


def make_state(eta: ArrayLike, nu: ArrayLike) -> Array:
    """13-state from eta = [x, y, z, phi, theta, psi] and nu."""
    eta = np.asarray(eta, dtype=float)
    return np.concatenate([eta[:3], euler_to_quaternion(*eta[3:]), np.asarray(nu, dtype=float)])


def kinetic_energy(M: Array, nu: Array) -> float:
    """1/2 nu^T M nu."""
    return 0.5 * float(nu @ M @ nu)
