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

The kinematics are one compiled formula, `_runs_kinematics`, evaluated along runs of
equally spaced points p_j = p_0 + j dp (a demi-hull's strips; a single point is a run of
one): along a run theta and k zeta are affine in j, so cos, sin and the exponentials
advance by recurrence (a rotation and a product per point) from their direct values at
j = 0, and only the first point of a run costs transcendental functions (and
exp(-k (2d - zeta)) is exp(-2kd) / exp(-k zeta)).  Points above the still water level or
below the sea bed take the values at it (zeta clipped), and the recurrence restarts where
a run comes back inside.
WaveField.packed holds the components for the kernels (columns SEA_*); wavenumber and
jonswap, used once at set-up, stay numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ship_plant.jit import kernel
from ship_plant.kinematics import Array

# Columns of WaveField.packed, one row per component: a, w, k, cos chi, sin chi, eps,
# 1 - exp(-2 k d), exp(-2 k d), d.
SEA_AMPLITUDE, SEA_OMEGA, SEA_K, SEA_COS_CHI, SEA_SIN_CHI, SEA_PHASE, SEA_NORM, SEA_E2, SEA_DEPTH = range(9)
SEA_COLUMNS = 9


@kernel
def _decays(k, zeta, e2):
    """(exp(-k zeta), exp(-k (2 d - zeta))) with e2 = exp(-2 k d): one exponential."""
    decay_a = math.exp(-k * zeta)
    return decay_a, (e2 / decay_a if decay_a > 1e-300 else 0.0)


TERMS = 7  # per point and component: velocity x y z, acceleration x y z, elevation


@kernel
def _runs_kinematics(sea, p0, dp, starts, counts, t, velocity, acceleration, elevation):
    """Add the waves' velocity, acceleration (NED) and elevation at the points of H runs.

    Run h holds the points p0[h] + j dp[h], j < counts[h], whose results go to rows
    starts[h] + j of velocity, acceleration (n, 3) and elevation (n,), which are added to
    (start them at zero; an elevation of length 0 is not computed).  sea: (C, SEA_COLUMNS)
    components.  Each point's TERMS terms are computed for every component (terms[:, j]),
    then summed into the point's rows in the order of the components.  Every array here is
    its own allocation (views into one shared array measured slower: they may alias).
    """
    n_c = sea.shape[0]
    with_elevation = elevation.shape[0] > 0
    longest = 0
    for h in range(p0.shape[0]):
        longest = max(longest, counts[h])
    amplitude, omega, k = np.empty(n_c), np.empty(n_c), np.empty(n_c)
    cos_chi, sin_chi, phase = np.empty(n_c), np.empty(n_c), np.empty(n_c)
    norm, e2, d = np.empty(n_c), np.empty(n_c), np.empty(n_c)
    wa, w2a = np.empty(n_c), np.empty(n_c)
    c, s, decay_a, decay_b = np.empty(n_c), np.empty(n_c), np.empty(n_c), np.empty(n_c)
    inside = np.zeros(n_c, dtype=np.bool_)  # decay_a, decay_b hold the previous point's, inside [0, d]
    c_step, s_step, a_step, b_step = np.ones(n_c), np.zeros(n_c), np.ones(n_c), np.ones(n_c)
    terms = np.empty((TERMS, longest, n_c))
    d_min = np.inf
    for i in range(n_c):
        amplitude[i], omega[i], k[i] = sea[i, SEA_AMPLITUDE], sea[i, SEA_OMEGA], sea[i, SEA_K]
        cos_chi[i], sin_chi[i], phase[i] = sea[i, SEA_COS_CHI], sea[i, SEA_SIN_CHI], sea[i, SEA_PHASE]
        norm[i], e2[i], d[i] = sea[i, SEA_NORM], sea[i, SEA_E2], sea[i, SEA_DEPTH]
        wa[i] = omega[i] * amplitude[i]
        w2a[i] = omega[i] * wa[i]
        d_min = min(d_min, d[i])
    for h in range(p0.shape[0]):
        count = counts[h]
        if count > 1 and (
            h == 0 or dp[h, 0] != dp[h - 1, 0] or dp[h, 1] != dp[h - 1, 1] or dp[h, 2] != dp[h - 1, 2]
        ):
            for i in range(n_c):  # the runs of a ship share the step
                step = -k[i] * (dp[h, 0] * cos_chi[i] + dp[h, 1] * sin_chi[i])
                c_step[i], s_step[i] = math.cos(step), math.sin(step)
                a_step[i] = math.exp(-k[i] * dp[h, 2])
                b_step[i] = 1.0 / a_step[i]
        for i in range(n_c):
            theta = omega[i] * t - k[i] * (p0[h, 0] * cos_chi[i] + p0[h, 1] * sin_chi[i]) + phase[i]
            c[i], s[i] = math.cos(theta), math.sin(theta)
            inside[i] = False
        all_inside = False  # the previous point was inside [0, d] for every component
        for j in range(count):
            if j > 0:
                for i in range(n_c):
                    c[i], s[i] = c[i] * c_step[i] - s[i] * s_step[i], s[i] * c_step[i] + c[i] * s_step[i]
            zeta = p0[h, 2] + j * dp[h, 2]
            if all_inside and 0.0 <= zeta <= d_min:  # and this one too: the recurrence, no branch
                for i in range(n_c):
                    decay_a[i], decay_b[i] = decay_a[i] * a_step[i], decay_b[i] * b_step[i]
            else:
                for i in range(n_c):
                    if zeta < 0.0:  # above the still water level: evaluated at it
                        decay_a[i], decay_b[i], inside[i] = True, e2[i], 0.0
                    elif zeta > d[i]:  # below the sea bed: at it
                        decay_a[i], decay_b[i] = _decays(k[i], d[i], e2[i])
                        inside[i] = False
                    elif inside[i]:
                        decay_a[i], decay_b[i] = decay_a[i] * a_step[i], decay_b[i] * b_step[i]
                    else:
                        decay_a[i], decay_b[i] = _decays(k[i], zeta, e2[i])
                        inside[i] = True
            all_inside = 0.0 <= zeta <= d_min
            for i in range(n_c):
                ch, sh = (decay_a[i] + decay_b[i]) / norm[i], (decay_a[i] - decay_b[i]) / norm[i]
                horizontal_v = wa[i] * ch * c[i]
                horizontal_a = -w2a[i] * ch * s[i]
                terms[0, j, i] = horizontal_v * cos_chi[i]
                terms[1, j, i] = horizontal_v * sin_chi[i]
                terms[2, j, i] = wa[i] * sh * s[i]  # NED z is down: subtracted
                terms[3, j, i] = horizontal_a * cos_chi[i]
                terms[4, j, i] = horizontal_a * sin_chi[i]
                terms[5, j, i] = w2a[i] * sh * c[i]  # subtracted
                terms[6, j, i] = amplitude[i] * c[i]
        for j in range(count):
            row = starts[h] + j
            v0, v1, v2 = velocity[row, 0], velocity[row, 1], velocity[row, 2]
            a0, a1, a2 = acceleration[row, 0], acceleration[row, 1], acceleration[row, 2]
            for i in range(n_c):
                v0 += terms[0, j, i]
                v1 += terms[1, j, i]
                v2 -= terms[2, j, i]
                a0 += terms[3, j, i]
                a1 += terms[4, j, i]
                a2 -= terms[5, j, i]
            velocity[row, 0], velocity[row, 1], velocity[row, 2] = v0, v1, v2
            acceleration[row, 0], acceleration[row, 1], acceleration[row, 2] = a0, a1, a2
            if with_elevation:
                e = elevation[row]
                for i in range(n_c):
                    e += terms[6, j, i]
                elevation[row] = e


@kernel
def batch_wave_kinematics(sea, points, t):
    """(C, SEA_COLUMNS), (n, 3) NED points -> velocity (n, 3), acceleration (n, 3), elevation (n,)."""
    n = points.shape[0]
    velocity, acceleration, elevation = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n)
    starts = np.arange(n)
    _runs_kinematics(
        sea, points, np.zeros((n, 3)), starts, np.ones(n, np.int64), t, velocity, acceleration, elevation
    )
    return velocity, acceleration, elevation


def stack_seas(seas: list[WaveField]) -> Array:
    """(M, C, SEA_COLUMNS): one sea per ship for the batch kernels, the shorter ones padded
    with components of zero amplitude (and norm 1, depth 1, so they add exactly zero)."""
    width = max((sea.packed.shape[0] for sea in seas), default=0)
    stacked = np.zeros((len(seas), width, SEA_COLUMNS))
    stacked[..., SEA_NORM] = 1.0
    stacked[..., SEA_DEPTH] = 1.0
    for i, sea in enumerate(seas):
        stacked[i, : sea.packed.shape[0]] = sea.packed
    return stacked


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
    packed: Array = field(init=False, repr=False, compare=False)  # (C, SEA_COLUMNS), for the kernels

    def __post_init__(self) -> None:
        packed = np.empty((self.amplitude.size, SEA_COLUMNS))
        packed[:, SEA_AMPLITUDE], packed[:, SEA_OMEGA], packed[:, SEA_K] = self.amplitude, self.omega, self.k
        packed[:, SEA_COS_CHI], packed[:, SEA_SIN_CHI] = np.cos(self.direction), np.sin(self.direction)
        packed[:, SEA_PHASE] = self.phase
        packed[:, SEA_NORM] = 1.0 - np.exp(-2 * self.k * self.depth)
        packed[:, SEA_E2] = np.exp(-2 * self.k * self.depth)
        packed[:, SEA_DEPTH] = self.depth
        object.__setattr__(self, "packed", packed)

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

    def _evaluate(self, points: Array, t: float) -> tuple[Array, Array, Array]:
        points = np.atleast_2d(np.asarray(points, dtype=float))
        if points.shape[1] == 2:  # horizontal positions: at the still water level
            points = np.column_stack([points, np.zeros(len(points))])
        return batch_wave_kinematics(self.packed, np.ascontiguousarray(points), float(t))

    def elevation(self, points: Array, t: float) -> Array:
        """Surface elevation (m, up) at points (n, 2 or 3)."""
        return self._evaluate(points, t)[2]

    def kinematics(self, points: Array, t: float) -> tuple[Array, Array]:
        """(velocity, acceleration), each (n, 3) in NED, of the water at points (n, 3) in NED.

        Points above the still water level are evaluated at it (linear theory ends there).
        """
        velocity, acceleration, _ = self._evaluate(points, t)
        return velocity, acceleration
