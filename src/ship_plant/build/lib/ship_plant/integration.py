"""Time integration of the 13-state: fixed-step RK4 (the plant) and solve_ivp (reference).

batch_rk4_step is the compiled, batch-first kernel (N ships, each with its model's row of
`params` or one row for all); rk4_step is its wrapper for one ship.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .dynamics import STATE_SIZE, WORK_SIZE, ShipModel, _state_derivative
from .jit import kernel
from .kinematics import Array, quaternion_to_euler

Derivative = Callable[[Array, Array], Array]  # f(x, tau) -> x_dot


@kernel
def normalize_quaternion(x):
    """x (13,) with its quaternion (entries 3:7) scaled to unit norm, in place."""
    norm = math.sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6])
    for j in range(3, 7):
        x[j] /= norm
    return x


@kernel
def batch_rk4_step(params, x, tau, dt, substeps):
    """(M, P), (N, 13), (N, 6) -> (N, 13): each ship advanced by dt in `substeps` RK4 steps.

    tau is held constant over the step (zero-order hold); the quaternion is renormalised
    after each sub-step.  params: M = 1 row for all ships or M = N (dynamics.pack_parameters).
    """
    n = x.shape[0]
    h = dt / substeps
    out = np.empty((n, STATE_SIZE))
    k = np.empty((4, STATE_SIZE))
    k1, k2, k3, k4 = k[0], k[1], k[2], k[3]
    stage = np.empty(STATE_SIZE)
    work = np.empty(WORK_SIZE)
    for i in range(n):
        p = params[i if params.shape[0] > 1 else 0]
        xi = out[i]
        xi[:] = x[i]
        for _ in range(substeps):
            _state_derivative(p, xi, tau[i], k1, work)
            for j in range(STATE_SIZE):
                stage[j] = xi[j] + 0.5 * h * k1[j]
            _state_derivative(p, stage, tau[i], k2, work)
            for j in range(STATE_SIZE):
                stage[j] = xi[j] + 0.5 * h * k2[j]
            _state_derivative(p, stage, tau[i], k3, work)
            for j in range(STATE_SIZE):
                stage[j] = xi[j] + h * k3[j]
            _state_derivative(p, stage, tau[i], k4, work)
            for j in range(STATE_SIZE):
                xi[j] = xi[j] + (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
            normalize_quaternion(xi)
    return out


def rk4_step(f: Derivative, x: Array, tau: Array, dt: float, substeps: int = 1) -> Array:
    """Advance x by dt with tau held constant (zero-order hold), in `substeps` RK4 steps.

    f is a ShipModel's state_derivative (the kernel integrates that model's equations).
    """
    model = getattr(f, "__self__", None)
    if not isinstance(model, ShipModel) or f.__name__ != "state_derivative":
        raise TypeError(f"rk4_step integrates a ShipModel's state_derivative, got {f!r}")
    x = np.ascontiguousarray(x, dtype=np.float64).reshape(1, STATE_SIZE)
    tau = np.ascontiguousarray(tau, dtype=np.float64).reshape(1, 6)
    return batch_rk4_step(model.params, x, tau, float(dt), int(substeps))[0]


def integrate_reference(
    f: Derivative, x0: Array, tau: Array, duration: float, rtol: float = 1e-11, atol: float = 1e-12
) -> Array:
    """Adaptive (DOP853) solution at t = duration with tau held: the accuracy reference."""
    from scipy.integrate import solve_ivp  # only here: scipy costs every node 0.2-0.5 s to import

    sol = solve_ivp(
        lambda _t, x: f(x, tau), (0.0, duration), np.asarray(x0, float), "DOP853", rtol=rtol, atol=atol
    )
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    return normalize_quaternion(sol.y[:, -1].copy())


def warm_up(model: ShipModel) -> None:
    """Compile or load the integrator's kernels (as dynamics.warm_up does the model's), once
    per process: the plant node calls it while it starts, not at its first step."""
    x = np.zeros(STATE_SIZE)
    x[3] = 1.0
    state_to_eta(rk4_step(model.state_derivative, x, np.zeros(6), 0.01))


def state_to_eta(x: Array) -> Array:
    """eta = [x, y, z, phi, theta, psi] of a 13-state, or (N, 6) of (N, 13)."""
    x = np.asarray(x, dtype=float)
    return np.concatenate([x[..., :3], quaternion_to_euler(x[..., 3:7])], axis=-1)
