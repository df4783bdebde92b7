"""A GNSS receiver: position and velocity with white noise and a slowly drifting bias.

position = truth + b(t) + v,  b: first-order Gauss-Markov (gauss_markov), v: white, per axis N, E, D.
velocity = truth + v_vel (white: Doppler velocity has no slow bias worth the name here).

The presets' totals are datasheet figures; a datasheet gives one accuracy, not its split into
a white part and a correlated part, so the split (most of it correlated, as multipath and the
atmosphere are) and the correlation times are this project's assumption, stated as such:

| preset | horizontal (CEP, datasheet) | vertical | velocity | source |
| rtk | 0.01 m + 1 ppm | 0.02 m (2x, assumed) | 0.05 m/s | u-blox ZED-F9P data sheet UBX-17051259 |
| sbas | 1.0 m | 2.0 m (2x, assumed) | 0.05 m/s | u-blox ZED-F9P data sheet (SBAS) |
| standalone | 2.5 m | 5.0 m (2x, assumed) | 0.1 m/s | u-blox NEO-M8 data sheet UBX-15031086 (GPS) |

CEP (50 % in a circle) of a circular normal is 1.1774 sigma, so sigma_h = CEP / 1.1774 per axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .gauss_markov import GaussMarkov

CEP_PER_SIGMA = math.sqrt(2.0 * math.log(2.0))  # 1.1774: CEP of a circular normal over its sigma


@dataclass(frozen=True)
class GnssGrade:
    """The noise of one receiver grade, 1 sigma per axis."""

    horizontal_sigma: float  # m, total, per horizontal axis
    vertical_sigma: float  # m, total
    velocity_sigma: float  # m/s, per axis
    bias_fraction: float  # of the total variance that is the Gauss-Markov bias (the rest white)
    bias_tau: float  # s, the bias's correlation time
    status: str  # sensor_msgs/NavSatStatus: fix, sbas_fix or gbas_fix

    @property
    def white_sigma(self) -> np.ndarray:
        total = np.array([self.horizontal_sigma, self.horizontal_sigma, self.vertical_sigma])
        return total * math.sqrt(1.0 - self.bias_fraction)

    @property
    def bias_sigma(self) -> np.ndarray:
        total = np.array([self.horizontal_sigma, self.horizontal_sigma, self.vertical_sigma])
        return total * math.sqrt(self.bias_fraction)


# bias_fraction and bias_tau: assumed (see the module's docstring).  RTK's residual error is
# mostly white at the receiver's rate; SBAS and standalone errors are dominated by slowly
# varying multipath and atmosphere residuals, correlated over minutes.
PRESETS = {
    "rtk": GnssGrade(0.01 / CEP_PER_SIGMA, 0.02 / CEP_PER_SIGMA, 0.05, 0.2, 60.0, "gbas_fix"),
    "sbas": GnssGrade(1.0 / CEP_PER_SIGMA, 2.0 / CEP_PER_SIGMA, 0.05, 0.8, 300.0, "sbas_fix"),
    "standalone": GnssGrade(2.5 / CEP_PER_SIGMA, 5.0 / CEP_PER_SIGMA, 0.1, 0.8, 300.0, "fix"),
}


class GnssModel:
    """Measurements at the receiver's period dt (s), from its own generator."""

    def __init__(self, grade: GnssGrade, dt: float, rng: np.random.Generator) -> None:
        self.grade, self.rng = grade, rng
        self.bias = GaussMarkov(grade.bias_sigma, grade.bias_tau, dt, rng, size=3)
        self.white = grade.white_sigma

    @property
    def position_variance(self) -> np.ndarray:
        """NED variances of a fix as the receiver reports them (white + bias), m^2."""
        return self.white**2 + self.grade.bias_sigma**2

    @property
    def velocity_variance(self) -> np.ndarray:
        return np.full(3, self.grade.velocity_sigma**2)

    def measure(self, position_ned: np.ndarray, velocity_ned: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(position NED m, velocity NED m/s) of one fix; the bias steps once per fix."""
        bias = self.bias.value.copy()
        position = position_ned + bias + self.white * self.rng.standard_normal(3)
        velocity = velocity_ned + self.grade.velocity_sigma * self.rng.standard_normal(3)
        self.bias.step()
        return position, velocity
