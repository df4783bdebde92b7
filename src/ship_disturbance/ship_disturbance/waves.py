"""Linear (Airy) waves: a regular wave or a JONSWAP sea as a sum of seeded components.

Each component i: amplitude a_i, frequency w_i (rad/s), wavenumber k_i from the finite-depth
dispersion relation w^2 = g k tanh(k d), propagation direction chi_i (rad, NED, the way
the wave travels), phase eps_i.  At a point (x, y) and depth zeta >= 0 below the still
water level (NED z):
    theta = w t - k (x cos chi + y sin chi) + eps
    elevation (up)      = a cos theta
    horizontal velocity = w a Ch cos theta      along chi
    vertical velocity   = w a Sh sin theta      upwards
    Ch = cosh(k (d - zeta)) / sinh(k d),  Sh = sinh(k (d - zeta)) / sinh(k d)
(Faltinsen 1990, Table 2.1).  Ch and Sh are written with exponentials, so deep water
(k d >> 1) does not overflow.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ship_plant.kinematics import Array


def wavenumber(omega: Array, depth: float, gravity: float = 9.81) -> Array:
    """k solving omega^2 = g k tanh(k d) (Newton from the deep-water k = omega^2 / g)."""
    omega = np.asarray(omega, dtype=float)
    k = omega**2 / gravity
    for _ in range(50):
        th = np.tanh(k * depth)
        f = gravity * k * th - omega**2
        df = gravity * th + gravity * k * depth * (1.0 - th * th)
        step = f / df
        k = k - step
        if np.all(np.abs(step) <= 1e-14 * k):
            break
    return k


def jonswap(omega: Array, hs: float, tp: float, gamma: float = 3.3) -> Array:
    """JONSWAP spectrum S(omega), m^2 s/rad (DNV-RP-C205 sec. 3.5.5).

    S = A_gamma 5/16 Hs^2 wp^4 w^-5 exp(-5/4 (w/wp)^-4) gamma^exp(-(w - wp)^2 / (2 s^2 wp^2)),
    A_gamma = 1 - 0.287 ln(gamma), s = 0.07 for w <= wp and 0.09 above.
    """
    omega = np.asarray(omega, dtype=float)
    wp = 2 * np.pi / tp
    sigma = np.where(omega <= wp, 0.07, 0.09)
    pm = 5.0 / 16.0 * hs**2 * wp**4 * omega**-5.0 * np.exp(-1.25 * (omega / wp) ** -4)
    return (1 - 0.287 * np.log(gamma)) * pm * gamma ** np.exp(-((omega - wp) ** 2) / (2 * sigma**2 * wp**2))


@dataclass(frozen=True)
class WaveField:
    amplitude: Array  # a_i, m
    omega: Array  # w_i, rad/s
    k: Array  # k_i, rad/m
    direction: Array  # chi_i, rad
    phase: Array  # eps_i, rad
    depth: float  # d, m

    @classmethod
    def none(cls) -> WaveField:
        empty = np.zeros(0)
        return cls(empty, empty, empty, empty, empty, 100.0)

    @classmethod
    def regular(cls, height: float, period: float, direction_deg: float, depth: float, gravity: float = 9.81):
        omega = np.array([2 * np.pi / period])
        return cls(
            np.array([height / 2]),
            omega,
            wavenumber(omega, depth, gravity),
            np.radians([direction_deg]),
            np.zeros(1),
            depth,
        )

    @classmethod
    def jonswap_sea(
        cls,
        hs: float,
        tp: float,
        gamma: float,
        direction_deg: float,
        depth: float,
        components: int,
        seed: int,
        gravity: float = 9.81,
    ) -> WaveField:
        """Long-crested JONSWAP sea: equal frequency bins over [0.5, 3] wp, one random phase each."""
        rng = np.random.default_rng(seed)
        wp = 2 * np.pi / tp
        edges = np.linspace(0.5 * wp, 3.0 * wp, components + 1)
        d_omega = edges[1] - edges[0]
        # a random frequency inside each bin avoids a series that repeats every 2 pi / d_omega
        omega = edges[:-1] + d_omega * rng.uniform(0.0, 1.0, components)
        amplitude = np.sqrt(2 * jonswap(omega, hs, tp, gamma) * d_omega)
        phase = rng.uniform(0.0, 2 * np.pi, components)
        direction = np.full(components, np.radians(direction_deg))
        return cls(amplitude, omega, wavenumber(omega, depth, gravity), direction, phase, depth)

    def _phase(self, points: Array, t: float) -> Array:
        """theta (n_points, n_components) at horizontal positions points[:, :2]."""
        along = np.outer(points[:, 0], np.cos(self.direction)) + np.outer(
            points[:, 1], np.sin(self.direction)
        )
        return self.omega * t - self.k * along + self.phase

    def elevation(self, points: Array, t: float) -> Array:
        """Surface elevation (m, up) at points (n, 2 or 3)."""
        points = np.atleast_2d(points)
        return np.cos(self._phase(points, t)) @ self.amplitude

    def kinematics(self, points: Array, t: float) -> tuple[Array, Array]:
        """(velocity, acceleration), each (n, 3) in NED, of the water at points (n, 3) in NED.

        Points above the still water level are evaluated at it (linear theory ends there).
        """
        points = np.atleast_2d(points)
        if self.amplitude.size == 0:
            zero = np.zeros((len(points), 3))
            return zero, zero.copy()
        zeta = np.clip(points[:, 2], 0.0, self.depth)[:, None]
        k, d = self.k, self.depth
        decay_a, decay_b = np.exp(-k * zeta), np.exp(-k * (2 * d - zeta))
        norm = 1.0 - np.exp(-2 * k * d)
        ch, sh = (decay_a + decay_b) / norm, (decay_a - decay_b) / norm
        theta = self._phase(points, t)
        c, s = np.cos(theta), np.sin(theta)
        wa = self.omega * self.amplitude
        w2a = self.omega * wa
        horizontal_v = wa * ch * c
        horizontal_a = -w2a * ch * s
        cos_chi, sin_chi = np.cos(self.direction), np.sin(self.direction)
        velocity = np.column_stack(
            [horizontal_v @ cos_chi, horizontal_v @ sin_chi, -(wa * sh * s).sum(axis=1)]  # NED z is down
        )
        acceleration = np.column_stack(
            [horizontal_a @ cos_chi, horizontal_a @ sin_chi, -(w2a * sh * c).sum(axis=1)]
        )
        return velocity, acceleration
