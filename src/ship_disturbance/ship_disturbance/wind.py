"""Wind loads: paper eq. 18 with Blendermann's (1994) direction-dependent coefficients.

tau = 1/2 rho_a V_rw^2 [C_X A_F, C_Y A_L, 0, C_K A_L H_M, 0, C_N A_L L] (Fossen 2021 sec. 10.1;
MSS blendermann94.m), H_M = A_L / L the mean height of the lateral area.

Relative wind (Fossen 2021 eq. 10.10), with the wind coming FROM direction beta_from (deg,
meteorological: 0 from north, 90 from east):
    u_rw = u - V_w cos(beta_to - psi),  v_rw = v - V_w sin(beta_to - psi),  beta_to = beta_from + pi
    V_rw = sqrt(u_rw^2 + v_rw^2),  gamma_rw = -atan2(v_rw, u_rw)  (0: head wind)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ship_plant.kinematics import Array

RHO_AIR = 1.224  # kg/m^3 at 20 C (as MSS blendermann94.m)


@dataclass(frozen=True)
class Windage:
    frontal_area: float  # A_F, m^2
    lateral_area: float  # A_L, m^2
    length: float  # L_oa, m
    centroid_height: float  # s_H, m above the waterline
    centroid_longitudinal: float  # s_L, m ahead of midships
    cd_t: float
    cd_l_bow: float  # CD_lAF at gamma = 0
    cd_l_stern: float  # CD_lAF at gamma = pi
    delta: float
    kappa: float

    @classmethod
    def from_vessel(cls, vessel) -> Windage:
        cd_t, bow, stern, delta, kappa = vessel["blendermann_coefficients"]
        return cls(
            vessel["frontal_area"],
            vessel["lateral_area"],
            vessel["length"],
            vessel["centroid_height"],
            vessel["centroid_longitudinal"],
            cd_t,
            bow,
            stern,
            delta,
            kappa,
        )


def blendermann_coefficients(gamma: float, w: Windage) -> tuple[float, float, float, float]:
    """(C_X, C_Y, C_K, C_N) at the relative wind angle gamma (rad, 0 = head wind).

    Blendermann's formulas hold for gamma in [0, pi]; the other side follows by symmetry
    (C_X even, C_Y C_K C_N odd in gamma).
    """
    side = 1.0 if gamma >= 0 else -1.0
    g = abs(math.remainder(gamma, 2 * math.pi))
    cd_l_af = w.cd_l_bow if g <= math.pi / 2 else w.cd_l_stern
    cd_l = cd_l_af * w.frontal_area / w.lateral_area
    den = 1.0 - 0.5 * w.delta * (1.0 - cd_l / w.cd_t) * math.sin(2.0 * g) ** 2
    cx = -cd_l_af * math.cos(g) / den
    cy = w.cd_t * math.sin(g) / den
    mean_height = w.lateral_area / w.length
    ck = w.kappa * (w.centroid_height / mean_height) * cy
    cn = (w.centroid_longitudinal / w.length - 0.18 * (g - math.pi / 2)) * cy
    return cx, side * cy, side * ck, side * cn


def relative_wind(nu: Array, psi: float, speed: float, direction_from_deg: float) -> tuple[float, float]:
    """(V_rw m/s, gamma_rw rad) of a wind of `speed` coming from `direction_from_deg`."""
    beta_to = math.radians(direction_from_deg) + math.pi
    u_rw = nu[0] - speed * math.cos(beta_to - psi)
    v_rw = nu[1] - speed * math.sin(beta_to - psi)
    return math.hypot(u_rw, v_rw), -math.atan2(v_rw, u_rw)


def wind_load(nu: Array, psi: float, speed: float, direction_from_deg: float, w: Windage) -> Array:
    """Body-frame wind wrench [X Y Z K M N] (N, N m)."""
    v_rw, gamma = relative_wind(nu, psi, speed, direction_from_deg)
    cx, cy, ck, cn = blendermann_coefficients(gamma, w)
    q = 0.5 * RHO_AIR * v_rw * v_rw
    mean_height = w.lateral_area / w.length
    return q * np.array(
        [
            cx * w.frontal_area,
            cy * w.lateral_area,
            0.0,
            ck * w.lateral_area * mean_height,
            0.0,
            cn * w.lateral_area * w.length,
        ]
    )


class GustProcess:
    """Gust speed as a first-order Gauss-Markov process, sampled exactly on each step.

    U_g(t + dt) = exp(-dt/T) U_g(t) + sigma sqrt(1 - exp(-2 dt/T)) N(0, 1): stationary,
    standard deviation sigma (m/s), correlation time T (s).  Seeded: the same seed and the
    same steps give the same gusts.
    """

    def __init__(self, sigma: float, correlation_time: float, seed: int) -> None:
        self.sigma, self.correlation_time = sigma, correlation_time
        self.rng = np.random.default_rng(seed)
        self.speed = sigma * self.rng.standard_normal() if sigma > 0 else 0.0

    def step(self, dt: float) -> float:
        """Advance by dt >= 0 and return the gust speed."""
        if self.sigma > 0 and dt > 0:
            decay = math.exp(-dt / self.correlation_time)
            self.speed = (
                decay * self.speed + self.sigma * math.sqrt(1 - decay * decay) * self.rng.standard_normal()
            )
        return self.speed
