"""The estimator's propagation and update compiled (numba, ship_plant.jit.kernel): the same formulas as
ship_sensors.estimator's numpy ones (tested equal to 1e-12), several times faster
(bench/bench_estimator.py).
"""

from __future__ import annotations

import math

import numpy as np

from ship_plant.jit import kernel


@kernel
def _rzyx(phi, theta, psi, out):
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    out[0, 0] = cpsi * cth
    out[0, 1] = -spsi * cphi + cpsi * sth * sphi
    out[0, 2] = spsi * sphi + cpsi * cphi * sth
    out[1, 0] = spsi * cth
    out[1, 1] = cpsi * cphi + sphi * sth * spsi
    out[1, 2] = -cpsi * sphi + sth * spsi * cphi
    out[2, 0] = -sth
    out[2, 1] = cth * sphi
    out[2, 2] = cth * cphi


@kernel
def _tzyx(phi, theta, out):
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, tth = math.cos(theta), math.tan(theta)
    out[0, 0], out[0, 1], out[0, 2] = 1.0, sphi * tth, cphi * tth
    out[1, 0], out[1, 1], out[1, 2] = 0.0, cphi, -sphi
    out[2, 0], out[2, 1], out[2, 2] = 0.0, sphi / cth, cphi / cth


@kernel
def _wrap(a):
    return math.pi - (math.pi - a) % (2.0 * math.pi)


@kernel
def predict(x, P, omega_m, f_m, has_sample, dt, qa, qg, phi, bias_var, gravity):
    """In place: x (18,), P (18, 18) over dt with the sample (omega_m, f_m) FRD (has_sample) or none.

    phi (9,) the biases' factors over dt, bias_var (9,) their stationary variances."""
    R = np.empty((3, 3))
    T = np.empty((3, 3))
    Rp = np.empty((3, 3))
    Rm = np.empty((3, 3))
    Tp = np.empty((3, 3))
    Tm = np.empty((3, 3))
    th = x[6:9].copy()
    _rzyx(th[0], th[1], th[2], R)
    _tzyx(th[0], th[1], T)
    omega = np.zeros(3)
    f = np.zeros(3)
    if has_sample:
        for i in range(3):
            omega[i] = omega_m[i] - x[9 + i]
            f[i] = f_m[i] - x[12 + i]
    else:
        for i in range(3):
            f[i] = -R[2, i] * gravity
    a = R @ f
    a[2] += gravity
    Ja = np.empty((3, 3))
    Jt = np.empty((3, 3))
    h = 1e-6
    for i in range(3):
        tp = th.copy()
        tm = th.copy()
        tp[i] += h
        tm[i] -= h
        _rzyx(tp[0], tp[1], tp[2], Rp)
        _rzyx(tm[0], tm[1], tm[2], Rm)
        _tzyx(tp[0], tp[1], Tp)
        _tzyx(tm[0], tm[1], Tm)
        Ja[:, i] = (Rp @ f - Rm @ f) / (2 * h)
        Jt[:, i] = (Tp @ omega - Tm @ omega) / (2 * h)
    F = np.eye(18)
    for i in range(3):
        F[i, 3 + i] = dt
        for j in range(3):
            F[i, 6 + j] = 0.5 * dt * dt * Ja[i, j]
            F[3 + i, 6 + j] = dt * Ja[i, j]
            F[6 + i, 6 + j] += dt * Jt[i, j]
            if has_sample:
                F[i, 12 + j] = -0.5 * dt * dt * R[i, j]
                F[3 + i, 12 + j] = -dt * R[i, j]
                F[6 + i, 9 + j] = -dt * T[i, j]
    Tw = T @ omega
    for i in range(3):
        x[i] += x[3 + i] * dt + 0.5 * a[i] * dt * dt
        x[3 + i] += a[i] * dt
        x[6 + i] += Tw[i] * dt
    x[8] = _wrap(x[8])
    G = np.zeros((18, 6))
    for i in range(3):
        for j in range(3):
            G[i, j] = 0.5 * dt * R[i, j]
            G[3 + i, j] = R[i, j]
            G[6 + i, 3 + j] = T[i, j]
    W = np.zeros((6, 6))
    for i in range(3):
        W[i, i] = qa
        W[3 + i, 3 + i] = qg
    Q = G @ W @ G.T
    for i in range(9):
        F[9 + i, 9 + i] = phi[i]
        x[9 + i] *= phi[i]
        Q[9 + i, 9 + i] += bias_var[i] * (1.0 - phi[i] * phi[i])
    P[:, :] = F @ P @ F.T + Q


@kernel
def update(x, P, H, Rm, y):
    """In place: the Joseph-form update of x, P by innovation y (m,), H (m, 18), Rm (m, m); its NIS."""
    PHt = P @ H.T
    S = H @ PHt + Rm
    Sinv = np.linalg.inv(S)
    K = PHt @ Sinv
    x += K @ y
    x[8] = _wrap(x[8])
    IKH = np.eye(18) - K @ H
    P[:, :] = IKH @ P @ IKH.T + K @ Rm @ K.T
    return y @ Sinv @ y


def warm_up() -> None:
    """Call every kernel once (compiled, or loaded from the cache): at a node's start, not its first step."""
    x, P = np.zeros(18), np.eye(18)
    predict(x, P, np.zeros(3), np.zeros(3), True, 0.01, 1e-6, 1e-6, np.ones(9), np.ones(9), 9.80665)
    update(x, P, np.eye(3, 18), np.eye(3), np.zeros(3))
