"""Wind loads: paper eq. 18 with Blendermann's (1994) direction-dependent coefficients.

tau = 1/2 rho_a V_rw^2 [C_X A_F, C_Y A_L, 0, C_K A_L H_M, 0, C_N A_L L] (Fossen 2021 sec. 10.1;
MSS blendermann94.m), H_M = A_L / L the mean height of the lateral area.

Relative wind (Fossen 2021 eq. 10.10), with the wind coming FROM direction beta_from (deg,
meteorological: 0 from north, 90 from east):
    u_rw = u - V_w cos(beta_to - psi),  v_rw = v - V_w sin(beta_to - psi),  beta_to = beta_from + pi
    V_rw = sqrt(u_rw^2 + v_rw^2),  gamma_rw = -atan2(v_rw, u_rw)  (0: head wind)

The formulas are compiled (_relative_wind, _blendermann, _wind_load); batch_wind_load
takes N ships, wind_load, relative_wind and blendermann_coefficients are one-ship wrappers.
The windage is packed for the kernels in Windage.packed (columns WINDAGE_*).  The gusts
(GustProcess) step by the compiled _gust_step (batch_gust_step for N ships at once); each
process draws its normals from its own numpy generator, GUST_BLOCK at a time (numpy gives
the same numbers drawn in a block as one by one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ship_plant.jit import kernel
from ship_plant.kinematics import Array

RHO_AIR = 1.224  # kg/m^3 at 20 C (as MSS blendermann94.m)
# Columns of Windage.packed.
(
    WINDAGE_FRONTAL,
    WINDAGE_LATERAL,
    WINDAGE_LENGTH,
    WINDAGE_HEIGHT,
    WINDAGE_LONGITUDINAL,
    WINDAGE_CD_T,
    WINDAGE_BOW,
    WINDAGE_STERN,
    WINDAGE_DELTA,
    WINDAGE_KAPPA,
) = range(10)
WINDAGE_SIZE = 10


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
    packed: Array = field(init=False, repr=False, compare=False)  # (WINDAGE_SIZE,) for the kernels

    def __post_init__(self) -> None:
        values = [getattr(self, name) for name in self.__dataclass_fields__ if name != "packed"]
        object.__setattr__(self, "packed", np.array(values, dtype=float))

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


@kernel
def _remainder(x, y):
    """math.remainder(x, y) (IEEE, exact), as CPython computes it: numba lacks it."""
    absx, absy = abs(x), abs(y)
    m = np.fmod(absx, absy)
    c = absy - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:  # half-way: the even multiple
        r = m - 2.0 * np.fmod(0.5 * (absx - m), absy)
    return math.copysign(1.0, x) * r


@kernel
def _blendermann(gamma, w):
    """(C_X, C_Y, C_K, C_N) at the relative wind angle gamma (rad, 0 = head wind); w packed.

    Blendermann's formulas hold for gamma in [0, pi]; the other side follows by symmetry
    (C_X even, C_Y C_K C_N odd in gamma).
    """
    side = 1.0 if gamma >= 0 else -1.0
    g = abs(_remainder(gamma, 2 * math.pi))
    cd_l_af = w[WINDAGE_BOW] if g <= math.pi / 2 else w[WINDAGE_STERN]
    cd_l = cd_l_af * w[WINDAGE_FRONTAL] / w[WINDAGE_LATERAL]
    den = 1.0 - 0.5 * w[WINDAGE_DELTA] * (1.0 - cd_l / w[WINDAGE_CD_T]) * math.sin(2.0 * g) ** 2
    cx = -cd_l_af * math.cos(g) / den
    cy = w[WINDAGE_CD_T] * math.sin(g) / den
    mean_height = w[WINDAGE_LATERAL] / w[WINDAGE_LENGTH]
    ck = w[WINDAGE_KAPPA] * (w[WINDAGE_HEIGHT] / mean_height) * cy
    cn = (w[WINDAGE_LONGITUDINAL] / w[WINDAGE_LENGTH] - 0.18 * (g - math.pi / 2)) * cy
    return cx, side * cy, side * ck, side * cn


@kernel
def _relative_wind(u, v, psi, speed, direction_from_deg):
    """(V_rw m/s, gamma_rw rad) of a wind of `speed` coming from `direction_from_deg`."""
    beta_to = math.radians(direction_from_deg) + math.pi
    u_rw = u - speed * math.cos(beta_to - psi)
    v_rw = v - speed * math.sin(beta_to - psi)
    return math.hypot(u_rw, v_rw), -math.atan2(v_rw, u_rw)


@kernel
def _wind_load(w, nu, psi, speed, direction_from_deg, out):
    """out = body-frame wind wrench [X Y Z K M N] (N, N m) of one ship."""
    v_rw, gamma = _relative_wind(nu[0], nu[1], psi, speed, direction_from_deg)
    cx, cy, ck, cn = _blendermann(gamma, w)
    q = 0.5 * RHO_AIR * v_rw * v_rw
    lateral, length = w[WINDAGE_LATERAL], w[WINDAGE_LENGTH]
    mean_height = lateral / length
    out[0] = q * (cx * w[WINDAGE_FRONTAL])
    out[1] = q * (cy * lateral)
    out[2] = q * 0.0
    out[3] = q * (ck * lateral * mean_height)
    out[4] = q * 0.0
    out[5] = q * (cn * lateral * length)


@kernel
def batch_wind_load(w, nu, psi, speed, direction_from_deg):
    """(WINDAGE_SIZE,), (N, 6), (N,), (N,), (N,) -> (N, 6) body-frame wind wrenches."""
    out = np.empty((nu.shape[0], 6))
    for i in range(nu.shape[0]):
        _wind_load(w, nu[i], psi[i], speed[i], direction_from_deg[i], out[i])
    return out


def blendermann_coefficients(gamma: float, w: Windage) -> tuple[float, float, float, float]:
    """(C_X, C_Y, C_K, C_N) at the relative wind angle gamma (rad, 0 = head wind)."""
    return _blendermann(float(gamma), w.packed)


def relative_wind(nu: Array, psi: float, speed: float, direction_from_deg: float) -> tuple[float, float]:
    """(V_rw m/s, gamma_rw rad) of a wind of `speed` coming from `direction_from_deg`."""
    return _relative_wind(float(nu[0]), float(nu[1]), float(psi), float(speed), float(direction_from_deg))


def wind_load(nu: Array, psi: float, speed: float, direction_from_deg: float, w: Windage) -> Array:
    """Body-frame wind wrench [X Y Z K M N] (N, N m)."""
    out = np.empty(6)
    nu = np.ascontiguousarray(nu, dtype=np.float64)
    _wind_load(w.packed, nu, float(psi), float(speed), float(direction_from_deg), out)
    return out


GUST_BLOCK = 256  # normals a GustProcess draws from its generator at a time


@kernel
def _gust_step(speed, sigma, correlation_time, dt, z):
    """The gust speed after dt: exp(-dt/T) speed + sigma sqrt(1 - exp(-2 dt/T)) z.

    Unchanged (and z unused) if sigma or dt is 0.
    """
    if sigma > 0 and dt > 0:
        decay = math.exp(-dt / correlation_time)
        return decay * speed + sigma * math.sqrt(1 - decay * decay) * z
    return speed


@kernel
def batch_gust_step(speed, sigma, correlation_time, dt, normals, cursor):
    """N gust processes advanced in place: speed, sigma, correlation_time, dt (N,).

    Ship i that steps (sigma, dt > 0) uses normals[i, cursor[i]] and advances cursor[i];
    the caller refills a row (GustProcess.normals) before its cursor passes the end.
    """
    for i in range(speed.shape[0]):
        if sigma[i] > 0 and dt[i] > 0:
            speed[i] = _gust_step(speed[i], sigma[i], correlation_time[i], dt[i], normals[i, cursor[i]])
            cursor[i] += 1
    return speed


class GustProcess:
    """Gust speed as a first-order Gauss-Markov process, sampled exactly on each step.

    U_g(t + dt) = exp(-dt/T) U_g(t) + sigma sqrt(1 - exp(-2 dt/T)) N(0, 1): stationary,
    standard deviation sigma (m/s), correlation time T (s).  Seeded: the same seed and the
    same steps give the same gusts.  One normal per step with sigma, dt > 0, in the order of
    the generator's stream (normals: the next ones, for batch_gust_step; unread: back).
    """

    def __init__(self, sigma: float, correlation_time: float, seed: int) -> None:
        self.sigma, self.correlation_time = sigma, correlation_time
        self.rng = np.random.default_rng(seed)
        self.speed = sigma * self.rng.standard_normal() if sigma > 0 else 0.0
        self._drawn = np.empty(0)  # drawn from rng, not used yet: _drawn[_next:]
        self._next = 0

    def normals(self, count: int) -> Array:
        """The stream's next `count` standard normals (used: a step will not draw them again)."""
        left = self._drawn[self._next :]
        if left.size < count:
            more = max(GUST_BLOCK, count - left.size)
            left = np.concatenate([left, self.rng.standard_normal(more)])
            self._drawn, self._next = left, 0
        self._next += count
        return left[:count]

    def unread(self, values: Array) -> None:
        """Put normals taken by normals() but not used back at the head of the stream."""
        if len(values):
            self._drawn = np.concatenate([np.asarray(values, dtype=float), self._drawn[self._next :]])
            self._next = 0

    def step(self, dt: float) -> float:
        """Advance by dt >= 0 and return the gust speed."""
        if self.sigma > 0 and dt > 0:
            z = float(self.normals(1)[0])
            self.speed = _gust_step(
                float(self.speed), float(self.sigma), float(self.correlation_time), float(dt), z
            )
        return self.speed
