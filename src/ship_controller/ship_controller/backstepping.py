"""Adaptive backstepping with a constant-bias estimate, fully actuated 3-DOF on the path:
a stand-in for the paper's ref. [37].

The paper compares itself with [37], "a time-varying feedback control law and a disturbance
adaptation law" on a 3-DOF ship; [37] itself is not available, so this is the documented law
of the same family (Fossen 2021 ch. 16.3, backstepping with a bias estimate; the structure
of MCSimPython's `adaptiveFS`, whose GPL code is not used), labelled everywhere
"stand-in for the paper's ref. [37]".  It needs a sway force: fully actuated in surge, sway
and yaw, like the Udwadia-Kalaba controller; roll is held by pid_autopilot's roll PD.

eta = [x, y, psi], nu = [u, v, r]; the desired pose is the path's closest point q, tangent
pi_h, travelled at path.speed U: eta_d = [q_x, q_y, pi_h], eta_d' = U [cos pi_h, sin pi_h,
kappa], eta_d'' = U^2 [-kappa sin pi_h, kappa cos pi_h, d kappa / ds] (guidance.Curve).

    z1 = R(psi)^T (eta - eta_d) (yaw by ssa),  alpha = R^T eta_d' - K1 z1,  z2 = nu - alpha,
    z1' = -S(r) z1 + z2 - K1 z1,  alpha' = -K1 z1' - S(r) R^T eta_d' + R^T eta_d'',
    theta_hat' = Gamma z2 (phi = [1]: a constant bias, N = 0),
    tau = M alpha' + C(nu) alpha + D(nu) alpha - P z1 - K2 z2 - theta_hat,

with S(r) = [[0, -r, 0], [r, 0, 0], [0, 0, 0]], M, C(nu) (Fossen 2021 eq. 6.43 for a diagonal
M) and D(nu) = D + D_n(|nu|) the nominal 3-DOF matrices of catamaran.yaml, and the cross term
-P z1, P = K2 K1, of the backstepping's second step (it cancels z1's coupling to z2 in
V = 1/2 z1^T P z1 + 1/2 z2^T M z2; Fossen 2021 ch. 16.3).

Gain rule: each axis's error obeys, linearised, (s + l1)(s + l2) = s^2 + beta s + alpha with
the Baumgarte pair of the constraint it replaces (path.alpha, path.beta for surge and sway;
path.heading_alpha, heading_beta for yaw): l1, l2 the roots (both omega_n when critically
damped), K1 = diag(l1), K2 = diag(l2 M_ii - D_ii), Gamma = (omega_n / 10) K2 (the bias an
integral action of T_i = 10 / omega_n, as the PID's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ship_plant.kinematics import Array
from ship_plant.vessel import VesselParameters

from .guidance import Curve, ssa
from .path import PathSpec
from .pid_autopilot import INTEGRAL_RATIO, HullTerms, RollPDGains, bandwidth, euler_and_nu

LABEL = "stand-in for the paper's ref. [37]"


def error_poles(alpha: float, beta: float) -> tuple[float, float, float]:
    """(l1, l2, omega_n): the real roots of s^2 + beta s + alpha (omega_n twice if complex)."""
    w, z = bandwidth(alpha, beta)
    if z < 1.0:
        return w, w, w
    root = math.sqrt(beta * beta / 4.0 - alpha)
    return beta / 2.0 - root, beta / 2.0 + root, w


def rotate_back(psi: Array, a: Array) -> Array:
    """R(psi)^T a of N ships: psi (N,), a (N, 3) [x, y, psi] rows in NED -> the body's."""
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([c * a[:, 0] + s * a[:, 1], -s * a[:, 0] + c * a[:, 1], a[:, 2]], axis=1)


def skew_yaw(r: Array, a: Array) -> Array:
    """S(r) a of N ships, S(r) = [[0, -r, 0], [r, 0, 0], [0, 0, 0]]: r (N,), a (N, 3)."""
    return np.stack([-r * a[:, 1], r * a[:, 0], np.zeros(len(r))], axis=1)


def times(M: Array, a: Array) -> Array:
    """M a of N ships: M (3, 3) (one for all) or (N, 3, 3), a (N, 3); summed in one order."""
    return M[..., :, 0] * a[:, 0:1] + M[..., :, 1] * a[:, 1:2] + M[..., :, 2] * a[:, 2:3]


@dataclass(frozen=True)
class BacksteppingGains:
    """stand-in for the paper's ref. [37]: K1, K2, P = K2 K1, Gamma, and the model it uses."""

    speed: float  # U, m/s
    k1: Array  # (3,) 1/s
    k2: Array  # (3,) N s/m, N m s
    gamma: Array  # (3,) adaptation, N/m, N m
    mass: Array  # (3, 3) M of surge, sway, yaw
    linear: Array  # (3,) D
    quadratic: Array  # (3,) D_n
    roll: RollPDGains

    @classmethod
    def from_vessel(
        cls, vessel: VesselParameters, path: PathSpec, roll_alpha: float = 4.0, roll_beta: float = 4.0
    ) -> BacksteppingGains:
        hull = HullTerms.from_vessel(vessel)
        idx = [0, 1, 5]
        M = vessel.mass_matrix[np.ix_(idx, idx)].copy()
        d, q = vessel.linear_damping[idx], vessel.quadratic_damping[idx]
        poles = [error_poles(path.alpha, path.beta)] * 2 + [
            error_poles(path.heading_alpha, path.heading_beta)
        ]
        k1 = np.array([p[0] for p in poles])
        k2 = np.array([p[1] * M[i, i] - d[i] for i, p in enumerate(poles)])
        gamma = np.array([p[2] / INTEGRAL_RATIO for p in poles]) * k2
        return cls(
            float(path.speed),
            k1,
            k2,
            gamma,
            M,
            d.copy(),
            q.copy(),
            RollPDGains.from_vessel(hull, roll_alpha, roll_beta),
        )


class AdaptiveBackstepping:
    """stand-in for the paper's ref. [37] for N ships: step_batch(X (N, 13), t) -> tau (N, 6) =
    [X, Y, 0, K, 0, N]; step(x13, t) is a batch of one."""

    label = LABEL

    def __init__(self, gains: BacksteppingGains, path: PathSpec, ships: int = 1) -> None:
        self.gains, self.path, self.ships = gains, path, ships
        self.theta_hat = np.zeros((ships, 3))  # the bias estimate, N, N, N m
        self.curve = Curve(path.curve, path.direction)
        self._last_t: float | None = None
        self.last_point = None

    def step_batch(self, X: Array, t: float) -> Array:
        g = self.gains
        h = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        angles, nu6 = euler_and_nu(X)
        psi = angles[:, 2]
        nu = nu6[:, [0, 1, 5]]
        point = self.curve.nearest(X[:, 0], X[:, 1])
        self.last_point = point
        pi_h, kappa, dkappa = point.angle, point.curvature, point.curvature_rate
        c, s, U = np.cos(pi_h), np.sin(pi_h), np.asarray(g.speed, dtype=float)
        UU = U * U
        eta_d_dot = np.stack([U * c, U * s, U * kappa], axis=1)
        eta_d_ddot = np.stack([UU * (-kappa * s), UU * (kappa * c), UU * dkappa], axis=1)
        error = np.stack([X[:, 0] - point.x, X[:, 1] - point.y, ssa(psi - pi_h)], axis=1)
        z1 = rotate_back(psi, error)
        body_d_dot = rotate_back(psi, eta_d_dot)
        alpha = body_d_dot - g.k1 * z1
        z2 = nu - alpha
        z1_dot = -skew_yaw(nu[:, 2], z1) + z2 - g.k1 * z1
        alpha_dot = -g.k1 * z1_dot - skew_yaw(nu[:, 2], body_d_dot) + rotate_back(psi, eta_d_ddot)
        M = np.asarray(g.mass, dtype=float)
        m11, m22 = M[..., 0, 0], M[..., 1, 1]
        u, v = nu[:, 0], nu[:, 1]
        coriolis = np.stack(
            [-m22 * v * alpha[:, 2], m11 * u * alpha[:, 2], m22 * v * alpha[:, 0] - m11 * u * alpha[:, 1]],
            axis=1,
        )
        damping = g.linear + g.quadratic * np.abs(nu)
        tau3 = (
            times(M, alpha_dot) + coriolis + damping * alpha - g.k2 * g.k1 * z1 - g.k2 * z2 - self.theta_hat
        )
        self.theta_hat = self.theta_hat + h * g.gamma * z2
        tau = np.zeros((len(X), 6))
        tau[:, [0, 1, 5]] = tau3
        tau[:, 3] = g.roll.moment(angles[:, 0], nu6[:, 3])
        return tau

    def step(self, x13: Array, t: float) -> Array:
        return self.step_batch(np.asarray(x13, dtype=float)[None], t)[0]
