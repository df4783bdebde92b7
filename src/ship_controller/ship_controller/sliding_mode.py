"""LOS + integral sliding-mode heading autopilot, surge PI and roll PD: a baseline.

Fossen 2021 eq. 16.479 (MSS `integralSMCheading`, PythonVehicleSimulator `integralSMC`), with
the Nomoto model T r' + r = K tau_N, K = T / M66, T = M66 / N_r of the nominal catamaran, so
the output is a yaw moment:

    e_psi = ssa(psi - psi_d), e_r = r - r_d, z = int e_psi dt,
    r_r' = a_d - 2 lambda e_r - lambda^2 e_psi,   r_r = r_d - 2 lambda e_psi - lambda^2 z,
    sigma = r - r_r,
    tau_N = (T r_r' + r_r - K_d sigma - K_sigma sat(sigma / phi_b)) / K
          = M66 r_r' + N_r r_r - N_r (K_d sigma + K_sigma sat(sigma / phi_b)).

On sigma = 0 the heading error obeys (s + lambda)^2 (int e) = 0; off it the nominal model
gives M66 sigma' = -N_r (1 + K_d) sigma - N_r K_sigma sat(.) + (what the model lacks).

Gain rule (from the same nominal matrices as the Udwadia-Kalaba controller, catamaran.yaml):
- lambda = omega_n of the heading constraint (sqrt(path.heading_alpha));
- K_d: the reaching rate (1 + K_d) / T = 2 zeta omega_n (path.heading_beta), K_d = T beta - 1;
- K_sigma: the unmodelled quadratic yaw damping at the largest turn rate r_max, over N_r:
  K_sigma = N_|r|r r_max^2 / N_r (the switching term then dominates it);
- phi_b = K_sigma / (2 zeta omega_n): inside the boundary layer the switching term adds the
  same reaching rate as K_d.
Guidance (adaptive LOS, reference model), surge PI and roll PD: pid_autopilot's, same rules.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ship_plant.kinematics import Array
from ship_plant.vessel import VesselParameters

from .guidance import ssa
from .path import PathSpec
from .pid_autopilot import (
    GUIDANCE_SEPARATION,
    HullTerms,
    LosAutopilot,
    LOSGains,
    RollPDGains,
    SurgePIGains,
    bandwidth,
)

MAX_TURN_RATE = 0.1  # rad/s: r_max of K_sigma's bound (a 15 m radius at 1.5 m/s)


@dataclass(frozen=True)
class IntegralSMCGains:
    lam: float  # lambda, rad/s
    kd: float  # K_d, -
    k_sigma: float  # K_sigma, rad/s
    phi_b: float  # boundary layer, rad/s
    m66: float  # T / K
    d66: float  # 1 / K

    @classmethod
    def from_vessel(
        cls, hull: HullTerms, alpha: float = 1.0, beta: float = 2.0, max_turn_rate: float = MAX_TURN_RATE
    ) -> IntegralSMCGains:
        w, z = bandwidth(alpha, beta)
        k_sigma = hull.q66 * max_turn_rate**2 / hull.d66
        return cls(
            w,
            hull.yaw_time_constant * 2.0 * z * w - 1.0,
            k_sigma,
            k_sigma / (2.0 * z * w),
            hull.m66,
            hull.d66,
        )


@dataclass
class IntegralSMC:
    gains: IntegralSMCGains
    ships: int = 1
    integral: Array = field(init=False)  # z = int ssa(psi - psi_d) dt, (N,)

    def __post_init__(self) -> None:
        self.integral = np.zeros(self.ships)

    def moment(self, psi, r, psi_d, r_d, a_d, h: float):
        g = self.gains
        e_psi = ssa(psi - psi_d)
        e_r = r - r_d
        r_r_dot = a_d - 2.0 * g.lam * e_r - g.lam**2 * e_psi
        r_r = r_d - 2.0 * g.lam * e_psi - g.lam**2 * self.integral
        sigma = r - r_r
        switching = g.k_sigma * np.clip(sigma / g.phi_b, -1.0, 1.0)
        self.integral = self.integral + h * e_psi
        return g.m66 * r_r_dot + g.d66 * r_r - g.d66 * (g.kd * sigma + switching)


@dataclass(frozen=True)
class LosIsmcGains:
    los: LOSGains
    heading: IntegralSMCGains
    surge: SurgePIGains
    roll: RollPDGains

    @classmethod
    def from_vessel(
        cls,
        vessel: VesselParameters,
        path: PathSpec,
        roll_alpha: float = 4.0,
        roll_beta: float = 4.0,
        separation: float = GUIDANCE_SEPARATION,
        max_turn_rate: float = MAX_TURN_RATE,
    ) -> LosIsmcGains:
        hull = HullTerms.from_vessel(vessel)
        return cls(
            LOSGains.from_path(path, separation),
            IntegralSMCGains.from_vessel(hull, path.heading_alpha, path.heading_beta, max_turn_rate),
            SurgePIGains.from_vessel(hull, path.speed, path.speed_beta),
            RollPDGains.from_vessel(hull, roll_alpha, roll_beta),
        )


class LosIsmcAutopilot(LosAutopilot):
    """LOS + Fossen's integral sliding-mode heading autopilot."""

    heading_law = IntegralSMC
