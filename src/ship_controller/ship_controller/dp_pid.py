"""Nonlinear MIMO PID for station keeping (dynamic positioning): a baseline regulator.

Fossen 2021 eq. 15.82 (MSS `PIDnonlinearMIMO`, PythonVehicleSimulator `DPpolePlacement`), in
surge, sway and yaw of the fully actuated catamaran, with roll held by pid_autopilot's roll PD:

    e = eta - eta_d (yaw by ssa),  z <- z + h e,
    tau = -R(psi)^T (K_p e + K_i z) - K_d nu,

eta = [x, y, psi], nu = [u, v, r]; the set point eta_sp is low-passed per axis,
eta_d' = (eta_sp - eta_d) / T_f, T_f = 5 / omega_n, starting at the initial pose.
A regulator: for holding a position and heading, not for following a path.

Gain rule (pole placement on the nominal catamaran's diagonal M = M_RB + M_A and linear D,
catamaran.yaml): M_ii s^2 + (D_ii + K_d) s + K_p = 0 at omega_n, zeta of a Baumgarte pair
(alpha, beta) (the path group's by default): K_p = M omega_n^2, K_d = 2 zeta omega_n M - D
(PVS subtracts D; MSS does not), K_i = (omega_n / 10) K_p.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ship_plant.kinematics import Array
from ship_plant.vessel import VesselParameters

from .backstepping import rotate_back
from .guidance import ssa
from .pid_autopilot import INTEGRAL_RATIO, HullTerms, RollPDGains, bandwidth, column, euler_and_nu

FILTER_RATIO = 5.0  # T_f = FILTER_RATIO / omega_n


@dataclass(frozen=True)
class DPPIDGains:
    setpoint: Array  # (3,) eta_sp = [x, y, psi], m, m, rad
    kp: Array  # (3,)
    kd: Array  # (3,)
    ki: Array  # (3,)
    filter_time: float  # T_f, s
    roll: RollPDGains

    @classmethod
    def from_vessel(
        cls,
        vessel: VesselParameters,
        setpoint,
        alpha: float = 1.0,
        beta: float = 2.0,
        roll_alpha: float = 4.0,
        roll_beta: float = 4.0,
    ) -> DPPIDGains:
        w, z = bandwidth(alpha, beta)
        idx = [0, 1, 5]
        M = np.diag(vessel.mass_matrix)[idx]
        D = vessel.linear_damping[idx]
        kp = M * w * w
        return cls(
            np.asarray(setpoint, dtype=float).reshape(3),
            kp,
            2.0 * z * w * M - D,
            kp * w / INTEGRAL_RATIO,
            FILTER_RATIO / w,
            RollPDGains.from_vessel(HullTerms.from_vessel(vessel), roll_alpha, roll_beta),
        )


class DPPID:
    """N ships: step_batch(X (N, 13), t) -> tau (N, 6) = [X, Y, 0, K, 0, N] in the body frame (FRD);
    step(x13, t) is a batch of one."""

    def __init__(self, gains: DPPIDGains, ships: int = 1) -> None:
        self.gains, self.ships = gains, ships
        self.integral = np.zeros((ships, 3))
        self.eta_d: Array | None = None  # the low-passed set point (N, 3)
        self._last_t: float | None = None

    def step_batch(self, X: Array, t: float) -> Array:
        g = self.gains
        h = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        angles, nu6 = euler_and_nu(X)
        psi = angles[:, 2]
        eta = np.stack([X[:, 0], X[:, 1], psi], axis=1)
        if self.eta_d is None:
            self.eta_d = eta.copy()
        eta_d = np.broadcast_to(self.eta_d, eta.shape)
        e = eta - eta_d
        e[:, 2] = ssa(e[:, 2])
        tau3 = -rotate_back(psi, g.kp * e + g.ki * self.integral) - g.kd * nu6[:, [0, 1, 5]]
        self.integral = self.integral + h * e
        step = g.setpoint - eta_d
        step[:, 2] = ssa(step[:, 2])
        self.eta_d = eta_d + h * step / column(g.filter_time)
        tau = np.zeros((len(X), 6))
        tau[:, [0, 1, 5]] = tau3
        tau[:, 3] = g.roll.moment(angles[:, 0], nu6[:, 3])
        return tau

    def step(self, x13: Array, t: float) -> Array:
        return self.step_batch(np.asarray(x13, dtype=float)[None], t)[0]
