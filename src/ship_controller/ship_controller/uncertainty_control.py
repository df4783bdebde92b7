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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ship_plant.kinematics import Array

SWITCHING_FUNCTIONS = ("cube", "sat", "tanh")
DISCRETISATIONS = ("implicit", "explicit")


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


def switching(kind: str, x: Array, gain: float, epsilon: float) -> Array:
    """G(x) = gain f(x / epsilon) elementwise."""
    y = x / epsilon
    if kind == "cube":
        return gain * y**3
    if kind == "sat":
        return gain * np.clip(y, -1.0, 1.0)
    if kind == "tanh":
        return gain * np.tanh(y)
    raise ValueError(f"switching function must be one of {SWITCHING_FUNCTIONS}, got '{kind}'")


def implicit_switching_argument(kind: str, s: Array, dt: float, gain: float, epsilon: float) -> Array:
    """The x that solves x + dt G(x) = s per component (G increasing, so one root)."""
    if dt <= 0.0:
        return np.array(s, dtype=float)
    a = dt * gain
    if kind == "cube":
        # (a / eps^3) x^3 + x - s = 0: one real root, in the cancellation-free sinh form of
        # the depressed cubic t^3 + p t + q = 0 with p > 0.
        c3 = a / epsilon**3
        r = np.sqrt(3.0 * c3)
        return (2.0 / r) * np.sinh(np.arcsinh(1.5 * s * r) / 3.0)
    if kind == "sat":
        linear = s / (1.0 + a / epsilon)  # |x| <= eps: x (1 + a / eps) = s
        return np.where(np.abs(linear) <= epsilon, linear, s - a * np.sign(s))
    if kind == "tanh":
        # Newton on f(x) = x + a tanh(x / eps) - s, kept inside the bracket [min(0, s), max(0, s)].
        lo, hi = np.minimum(0.0, s), np.maximum(0.0, s)
        x = s / (1.0 + a / epsilon)
        for _ in range(60):
            th = np.tanh(x / epsilon)
            f = x + a * th - s
            if np.all(np.abs(f) <= 1e-15 * (1.0 + np.abs(s))):
                break
            lo, hi = np.where(f < 0, x, lo), np.where(f > 0, x, hi)
            x = x - f / (1.0 + (a / epsilon) * (1.0 - th * th))
            x = np.where((x <= lo) | (x >= hi), 0.5 * (lo + hi), x)
        return x
    raise ValueError(f"switching function must be one of {SWITCHING_FUNCTIONS}, got '{kind}'")


class UncertaintyCompensator:
    """The state (nu_hat, e) of the compensation and one sampled step of it."""

    def __init__(
        self,
        M: Array,
        gains: CompensationGains | None = None,
        switching_function: str = "cube",
        discretisation: str = "implicit",
    ) -> None:
        if switching_function not in SWITCHING_FUNCTIONS:
            raise ValueError(
                f"switching_function must be one of {SWITCHING_FUNCTIONS}, got '{switching_function}'"
            )
        if discretisation not in DISCRETISATIONS:
            raise ValueError(f"discretisation must be one of {DISCRETISATIONS}, got '{discretisation}'")
        self.M = np.array(M, dtype=float)
        self.gains = gains or CompensationGains()
        self.kind = switching_function
        self.implicit = discretisation == "implicit"
        self.nu_hat: Array | None = None
        self.e = np.zeros(6)
        self._nominal_acceleration = np.zeros(6)

    def step(self, nu: Array, dt: float, nominal_acceleration: Array) -> tuple[Array, Array]:
        """(Q^u, s) at a new measurement nu, dt after the previous one.

        nominal_acceleration is M^-1 (Q + Q^c) at this measurement; it drives nu_hat
        over the next interval.  The first call starts nu_hat at nu (e = 0).
        """
        g = self.gains
        if self.nu_hat is None:
            self.nu_hat = np.array(nu, dtype=float)
        else:
            self.nu_hat = self.nu_hat + dt * self._nominal_acceleration
        self._nominal_acceleration = np.array(nominal_acceleration, dtype=float)
        e_dot = nu - self.nu_hat
        self.e = self.e + dt * e_dot
        s = g.k * self.e + e_dot
        x = implicit_switching_argument(self.kind, s, dt, g.switching_gain, g.epsilon) if self.implicit else s
        u_ddot = -g.k * e_dot - switching(self.kind, x, g.switching_gain, g.epsilon)
        return self.M @ u_ddot, s
