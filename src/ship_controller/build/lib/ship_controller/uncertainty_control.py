"""Uncertainty compensation Q^u = M u_ddot (paper eqs. 36-44; Udwadia & Wanichanon 2014).

The controller integrates an estimate nu_hat of the nominal constrained system from the
measured state, nu_hat_dot = M^-1 (Q + Q^c); e_dot = nu - nu_hat, e = int e_dot dt,
s = k e + e_dot (eq. 38), u_ddot = -k e_dot - G(s) with the switching term
G(s) = c f(s/eps), c = n sigma alpha_c (Gamma + beta0) / alpha0 (eq. 37), and f the cube
of the paper, or sat or tanh.

The law is stiff (c ~ 1.2e4 with the paper's values).  In a sampled loop, where u_ddot
is held over the step dt, the explicit form G(s_k) overshoots and diverges once a
persistent unknown load acts.  The implicit (backward-Euler) form of Acary & Brogliato
(Systems & Control Letters 2010) solves x + dt G(x) = s_k per component and applies G(x):
it cannot overshoot zero and is the default.

Compiled, batch-first (ship_controller.jit): `_switching`, `_implicit_argument` and
`_compensate` are the formulas of one ship, `batch_compensate` runs them over a leading
axis of N ships with the compensator's state in one (N, STATE_SIZE) array, and
UncertaintyCompensator is the wrapper (one ship: step; N ships: step_batch).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ship_plant.dynamics import _matvec6
from ship_plant.kinematics import Array

from .jit import kernel

SWITCHING_FUNCTIONS = ("cube", "sat", "tanh")
DISCRETISATIONS = ("implicit", "explicit")
CUBE, SAT, TANH = 0, 1, 2  # the kernels' codes of SWITCHING_FUNCTIONS

# Layout of one ship's row of the compensator state (N, STATE_SIZE).
S_NU_HAT = 0  # (6,) the nominal estimate nu_hat
S_E = 6  # (6,) e = int e_dot dt
S_ACCELERATION = 12  # (6,) M^-1 (Q + Q^c) of the last step: drives nu_hat over the next interval
S_STARTED = 18  # 0 before the first step (nu_hat starts at nu), 1 after
STATE_SIZE = 19
# Layout of a row of `gain_rows` (G, GAIN_SIZE), G = 1 for all ships or G = N (pack_gains).
G_K, G_SWITCHING_GAIN, G_EPSILON = 0, 1, 2
GAIN_SIZE = 3


@dataclass(frozen=True)
class CompensationGains:
    """Parameters of eqs. 37-43; defaults are the paper's (section 6.2)."""

    n: int = 6
    k: float = 10.0
    sigma: float = 1.0
    beta0: float = 10.0
    gamma: float = 0.035  # Gamma, bound on the uncertain acceleration (eq. 39)
    alpha_c: float = 2.0
    alpha0: float = 0.01
    epsilon: float = 1e-2

    @property
    def switching_gain(self) -> float:
        """c = n sigma alpha_c (Gamma + beta0) / alpha0."""
        return self.n * self.sigma * self.alpha_c * (self.gamma + self.beta0) / self.alpha0

    def gain_condition_margin(self, mass_uncertainty_bound: float) -> float:
        """1 - n sigma ||Mbar||_inf - alpha0 (eq. 40); >= 0 when the sufficient condition holds.

        With deltaM = d M, Mbar = I - (I + M^-1 deltaM)^-1 = d / (1 + d) I (eq. 41).
        """
        d = mass_uncertainty_bound
        return 1.0 - self.n * self.sigma * d / (1.0 + d) - self.alpha0


def pack_gains(gains: CompensationGains) -> Array:
    """One row (GAIN_SIZE,) of the kernels' gains: k, c = switching_gain, epsilon."""
    return np.array([gains.k, gains.switching_gain, gains.epsilon], dtype=float)


def switching_code(kind: str) -> int:
    if kind not in SWITCHING_FUNCTIONS:
        raise ValueError(f"switching function must be one of {SWITCHING_FUNCTIONS}, got '{kind}'")
    return SWITCHING_FUNCTIONS.index(kind)


# ---- per-ship formulas (compiled) --------------------------------------------------------


@kernel
def _switching(kind, x, gain, epsilon):
    """G(x) = gain f(x / epsilon) of one component; kind CUBE, SAT or TANH."""
    y = x / epsilon
    if kind == CUBE:
        return gain * y**3
    if kind == SAT:
        return gain * (1.0 if y > 1.0 else (-1.0 if y < -1.0 else y))
    return gain * math.tanh(y)


@kernel
def _implicit_argument(kind, s, dt, gain, epsilon, out):
    """out = the x that solves x + dt G(x) = s per component (G increasing, so one root).

    s and out (L,): one ship's 6 components (or any vector, as one: the tanh iteration
    stops when every component has converged)."""
    n = s.shape[0]
    if dt <= 0.0:
        out[:] = s
        return
    a = dt * gain
    if kind == CUBE:
        # (a / eps^3) x^3 + x - s = 0: one real root, in the cancellation-free sinh form of
        # the depressed cubic t^3 + p t + q = 0 with p > 0.
        c3 = a / epsilon**3
        r = math.sqrt(3.0 * c3)
        for j in range(n):
            out[j] = (2.0 / r) * math.sinh(math.asinh(1.5 * s[j] * r) / 3.0)
        return
    if kind == SAT:
        for j in range(n):
            linear = s[j] / (1.0 + a / epsilon)  # |x| <= eps: x (1 + a / eps) = s
            sign = 1.0 if s[j] > 0 else (-1.0 if s[j] < 0 else 0.0)
            out[j] = linear if abs(linear) <= epsilon else s[j] - a * sign
        return
    # tanh: Newton on f(x) = x + a tanh(x / eps) - s, kept inside the bracket [min(0, s), max(0, s)].
    lo, hi, th, f = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    x = out
    for j in range(n):
        lo[j], hi[j] = min(0.0, s[j]), max(0.0, s[j])
        x[j] = s[j] / (1.0 + a / epsilon)
    for _ in range(60):
        converged = True
        for j in range(n):
            th[j] = math.tanh(x[j] / epsilon)
            f[j] = x[j] + a * th[j] - s[j]
            converged = converged and abs(f[j]) <= 1e-15 * (1.0 + abs(s[j]))
        if converged:
            break
        for j in range(n):
            if f[j] < 0:
                lo[j] = x[j]
            if f[j] > 0:
                hi[j] = x[j]
            x[j] = x[j] - f[j] / (1.0 + (a / epsilon) * (1.0 - th[j] * th[j]))
            if x[j] <= lo[j] or x[j] >= hi[j]:
                x[j] = 0.5 * (lo[j] + hi[j])


@kernel
def _compensate(M, g, kind, implicit, nu, dt, acceleration, state, Qu, s):
    """One ship's step: (Q^u, s) into Qu, s (6,); state (STATE_SIZE,) updated in place.

    M (6, 6) nominal mass matrix, g (GAIN_SIZE,) gains, nu the measured velocity, dt since the
    previous step, acceleration = M^-1 (Q + Q^c) at this measurement (drives nu_hat next).
    """
    k, gain, epsilon = g[G_K], g[G_SWITCHING_GAIN], g[G_EPSILON]
    nu_hat = state[S_NU_HAT : S_NU_HAT + 6]
    e = state[S_E : S_E + 6]
    last = state[S_ACCELERATION : S_ACCELERATION + 6]
    if state[S_STARTED] == 0.0:
        nu_hat[:] = nu
        state[S_STARTED] = 1.0
    else:
        for j in range(6):
            nu_hat[j] = nu_hat[j] + dt * last[j]
    last[:] = acceleration
    e_dot = np.empty(6)
    for j in range(6):
        e_dot[j] = nu[j] - nu_hat[j]
        e[j] = e[j] + dt * e_dot[j]
        s[j] = k * e[j] + e_dot[j]
    x = np.empty(6)
    if implicit:
        _implicit_argument(kind, s, dt, gain, epsilon, x)
    else:
        x[:] = s
    u_ddot = np.empty(6)
    for j in range(6):
        u_ddot[j] = -k * e_dot[j] - _switching(kind, x[j], gain, epsilon)
    _matvec6(M, u_ddot, Qu)


# ---- batch kernels ----------------------------------------------------------------------------


@kernel
def batch_switching(kind, x, gain, epsilon):
    """(L,) -> (L,) G(x) componentwise."""
    out = np.empty(x.shape[0])
    for j in range(x.shape[0]):
        out[j] = _switching(kind, x[j], gain, epsilon)
    return out


@kernel
def batch_implicit_argument(kind, s, dt, gain, epsilon):
    """(N, L) -> (N, L): _implicit_argument of each row (a ship's components)."""
    out = np.empty(s.shape)
    for i in range(s.shape[0]):
        _implicit_argument(kind, s[i], dt, gain, epsilon, out[i])
    return out


@kernel
def batch_compensate(M, gain_rows, kind, implicit, nu, dt, acceleration, state):
    """(K, 6, 6), (G, GAIN_SIZE), int, bool, (N, 6), float, (N, 6), (N, STATE_SIZE) -> (N, 6) Q^u, (N, 6) s.

    K, G = 1 (shared) or N (per ship); state is updated in place."""
    n = nu.shape[0]
    Qu = np.empty((n, 6))
    s = np.empty((n, 6))
    for i in range(n):
        _compensate(
            M[i if M.shape[0] > 1 else 0],
            gain_rows[i if gain_rows.shape[0] > 1 else 0],
            kind,
            implicit,
            nu[i],
            dt,
            acceleration[i],
            state[i],
            Qu[i],
            s[i],
        )
    return Qu, s


# ---- one ship or N: wrappers --------------------------------------------------------------


def switching(kind: str, x: Array, gain: float, epsilon: float) -> Array:
    """G(x) = gain f(x / epsilon) elementwise."""
    x = np.asarray(x, dtype=float)
    flat = np.ascontiguousarray(x.reshape(-1))
    return batch_switching(switching_code(kind), flat, float(gain), float(epsilon)).reshape(x.shape)


def implicit_switching_argument(kind: str, s: Array, dt: float, gain: float, epsilon: float) -> Array:
    """The x that solves x + dt G(x) = s per component (G increasing, so one root); s is one vector."""
    s = np.asarray(s, dtype=float)
    flat = np.ascontiguousarray(s.reshape(1, -1))
    return batch_implicit_argument(
        switching_code(kind), flat, float(dt), float(gain), float(epsilon)
    ).reshape(s.shape)


class UncertaintyCompensator:
    """The state (nu_hat, e) of the compensation and one sampled step of it, for `ships` ships.

    step is one ship's (ships = 1), step_batch N ships' at once (ships = N): the state is one
    (ships, STATE_SIZE) array (`state`), started at the first step.  `gains` is one
    CompensationGains for every ship, or a sequence of `ships` of them (a sweep over gains);
    setting it takes effect at the next step.
    """

    def __init__(
        self,
        M: Array,
        gains: CompensationGains | Sequence[CompensationGains] | None = None,
        switching_function: str = "cube",
        discretisation: str = "implicit",
        ships: int = 1,
    ) -> None:
        if switching_function not in SWITCHING_FUNCTIONS:
            raise ValueError(
                f"switching_function must be one of {SWITCHING_FUNCTIONS}, got '{switching_function}'"
            )
        if discretisation not in DISCRETISATIONS:
            raise ValueError(f"discretisation must be one of {DISCRETISATIONS}, got '{discretisation}'")
        if ships < 1:
            raise ValueError(f"ships must be >= 1, got {ships}")
        self.M = np.array(M, dtype=float)
        self.mass = np.ascontiguousarray(self.M.reshape(1, 6, 6))
        self.ships = int(ships)
        self.kind = switching_function
        self.code = switching_code(switching_function)
        self.implicit = discretisation == "implicit"
        self.state = np.zeros((self.ships, STATE_SIZE))
        self.gains = gains or CompensationGains()

    @property
    def gains(self) -> CompensationGains | list[CompensationGains]:
        return self._gains

    @gains.setter
    def gains(self, gains: CompensationGains | Sequence[CompensationGains]) -> None:
        if isinstance(gains, CompensationGains):
            rows = pack_gains(gains)[None]
        else:
            gains = list(gains)
            if len(gains) != self.ships:
                raise ValueError(f"gains: one CompensationGains or {self.ships}, got {len(gains)}")
            rows = np.array([pack_gains(g) for g in gains])
        self._gains, self.gain_rows = gains, np.ascontiguousarray(rows)

    @property
    def nu_hat(self) -> Array | None:
        """nu_hat of one ship (6,) or of N (N, 6); None before the first step."""
        if not self.state[0, S_STARTED]:
            return None
        v = self.state[:, S_NU_HAT : S_NU_HAT + 6]
        return v[0] if self.ships == 1 else v

    @property
    def e(self) -> Array:
        v = self.state[:, S_E : S_E + 6]
        return v[0] if self.ships == 1 else v

    def condition_on_applied(self, applied_minus_demanded: Array) -> None:
        """Anti-windup for actuators that cannot apply Q^c + Q^u (ship_controller.actuation).

        nu_hat is the nominal ship under Q^c; where the actuators deliver tau_a instead of
        the demand Q^c + Q^u, e would grow by what they fell short of, and the switching
        term with it (measured: Q^u at 1e8 N within 3 s).  Conditioning the estimate on
        what is applied (Hanus, Kinnaert & Henrotte 1987) drives it over the next interval
        by M^-1 (Q + tau_a - Q^u) instead: e then holds what the model does not know,
        whether or not Q^u could be applied.  applied_minus_demanded: (6,) or (N, 6),
        tau_a - (Q^c + Q^u) of this step, after step()."""
        shortfall = np.asarray(applied_minus_demanded, dtype=float).reshape(-1, 6)
        self.state[:, S_ACCELERATION : S_ACCELERATION + 6] += shortfall @ np.linalg.inv(self.M).T

    def step(self, nu: Array, dt: float, nominal_acceleration: Array) -> tuple[Array, Array]:
        """(Q^u, s) at a new measurement nu, dt after the previous one (one ship).

        nominal_acceleration is M^-1 (Q + Q^c) at this measurement; it drives nu_hat
        over the next interval.  The first call starts nu_hat at nu (e = 0).
        """
        Qu, s = self.step_batch(np.asarray(nu)[None], dt, np.asarray(nominal_acceleration)[None])
        return Qu[0], s[0]

    def step_batch(self, nu: Array, dt: float, nominal_acceleration: Array) -> tuple[Array, Array]:
        """(Q^u (N, 6), s (N, 6)) of N = ships ships: nu, nominal_acceleration (N, 6)."""
        nu = np.ascontiguousarray(nu, dtype=np.float64)
        if nu.shape != (self.ships, 6):
            raise ValueError(f"nu: expected shape ({self.ships}, 6), got {nu.shape}")
        acceleration = np.ascontiguousarray(nominal_acceleration, dtype=np.float64).reshape(self.ships, 6)
        return batch_compensate(
            self.mass, self.gain_rows, self.code, self.implicit, nu, float(dt), acceleration, self.state
        )
