"""A heading sensor (a satellite or fluxgate compass, declination corrected): true heading, white noise.

Default 0.5 deg (0.0087 rad) one sigma: the order of a marine satellite compass's stated
heading accuracy (e.g. Furuno SC-33, 0.4 deg rms; Hemisphere V104, 0.3-0.75 deg rms by
baseline), and within IMO A.424(XI)'s 0.75 deg for gyro-compasses.  Reported as REP-103
yaw (from east, counter-clockwise) in (-pi, pi].
"""

from __future__ import annotations

import numpy as np

from .frames import euler_zyx, wrap, yaw_enu_from_ned

DEFAULT_SIGMA = 0.0087  # rad


class CompassModel:
    def __init__(self, sigma: float, rng: np.random.Generator) -> None:
        if not sigma >= 0:
            raise ValueError(f"compass sigma {sigma} must be 0 or more")
        self.sigma, self.rng = sigma, rng

    def measure(self, q_ned_frd: np.ndarray) -> float:
        """REP-103 yaw of one sample, rad."""
        heading = euler_zyx(q_ned_frd)[2]
        return wrap(yaw_enu_from_ned(heading) + self.sigma * self.rng.standard_normal())
