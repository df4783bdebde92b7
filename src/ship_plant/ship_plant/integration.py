"""Time integration of the 13-state: fixed-step RK4 (the plant) and solve_ivp (reference)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

from .kinematics import Array, quaternion_to_euler

Derivative = Callable[[Array, Array], Array]  # f(x, tau) -> x_dot


def normalize_quaternion(x: Array) -> Array:
    """x with its quaternion (entries 3:7) scaled to unit norm, in place."""
    x[3:7] /= np.linalg.norm(x[3:7])
    return x


def rk4_step(f: Derivative, x: Array, tau: Array, dt: float, substeps: int = 1) -> Array:
    """Advance x by dt with tau held constant (zero-order hold), in `substeps` RK4 steps."""
    h = dt / substeps
    x = np.array(x, dtype=float)
    for _ in range(substeps):
        k1 = f(x, tau)
        k2 = f(x + 0.5 * h * k1, tau)
        k3 = f(x + 0.5 * h * k2, tau)
        k4 = f(x + h * k3, tau)
        x = normalize_quaternion(x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
    return x


def integrate_reference(
    f: Derivative, x0: Array, tau: Array, duration: float, rtol: float = 1e-11, atol: float = 1e-12
) -> Array:
    """Adaptive (DOP853) solution at t = duration with tau held: the accuracy reference."""
    sol = solve_ivp(
        lambda _t, x: f(x, tau), (0.0, duration), np.asarray(x0, float), "DOP853", rtol=rtol, atol=atol
    )
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    return normalize_quaternion(sol.y[:, -1].copy())


def state_to_eta(x: Array) -> Array:
    """eta = [x, y, z, phi, theta, psi] of a 13-state."""
    return np.concatenate([x[:3], quaternion_to_euler(x[3:7])])
