"""Rigid-body kinematics in Fossen's notation (NED world frame, FRD body frame).

eta = [x, y, z, phi, theta, psi] (position in NED, ZYX Euler angles),
nu = [u, v, w, p, q, r] (body-frame linear and angular velocity).
Quaternions are [w, x, y, z] (scalar first), rotating body vectors into NED.

Each formula is written once, as a compiled per-ship function (`_rotation`, ...) that the
batch kernels here, in dynamics, integration and ship_disturbance call.  The public
functions take one ship or a leading axis of N: quaternion_to_rotation of (4,) gives (3, 3),
of (N, 4) gives (N, 3, 3).  `skew` stays numpy: it builds constant matrices, off the hot path.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .jit import kernel

Array = NDArray[np.float64]


def skew(a: ArrayLike) -> Array:
    """S(a) with S(a) b = a x b."""
    x, y, z = np.asarray(a, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


# ---- per-ship formulas (compiled; write into `out`) ------------------------------------


@kernel
def _rzyx(phi, theta, psi, out):
    """Rotation matrix body -> NED for ZYX Euler angles (eq. 7)."""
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
    """Euler-angle rate matrix (eq. 8): Theta_dot = T(Theta) omega. Singular at theta = +-90 deg."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, tth = math.cos(theta), math.tan(theta)
    out[0, 0], out[0, 1], out[0, 2] = 1.0, sphi * tth, cphi * tth
    out[1, 0], out[1, 1], out[1, 2] = 0.0, cphi, -sphi
    out[2, 0], out[2, 1], out[2, 2] = 0.0, sphi / cth, cphi / cth


@kernel
def _euler_to_quaternion(phi, theta, psi, out):
    """Unit quaternion [w, x, y, z] of the ZYX Euler angles."""
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    out[0] = cr * cp * cy + sr * sp * sy
    out[1] = sr * cp * cy - cr * sp * sy
    out[2] = cr * sp * cy + sr * cp * sy
    out[3] = cr * cp * sy - sr * sp * cy


@kernel
def _quaternion_to_euler(q, out):
    """ZYX Euler angles [phi, theta, psi] of a unit quaternion; theta clipped to [-pi/2, pi/2]."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    out[0] = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    out[1] = math.asin(min(max(2 * (w * y - z * x), -1.0), 1.0))
    out[2] = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


@kernel
def _quaternion_yaw(q):
    """psi of _quaternion_to_euler alone."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


@kernel
def _rotation(q, out):
    """Rotation matrix body -> NED of a unit quaternion [w, x, y, z]."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    out[0, 0] = 1 - 2 * (y * y + z * z)
    out[0, 1] = 2 * (x * y - z * w)
    out[0, 2] = 2 * (x * z + y * w)
    out[1, 0] = 2 * (x * y + z * w)
    out[1, 1] = 1 - 2 * (x * x + z * z)
    out[1, 2] = 2 * (y * z - x * w)
    out[2, 0] = 2 * (x * z - y * w)
    out[2, 1] = 2 * (y * z + x * w)
    out[2, 2] = 1 - 2 * (x * x + y * y)


@kernel
def _quaternion_rate(q, omega, out):
    """q_dot = 1/2 q (x) [0, omega] for body angular velocity omega = [p, q, r]."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    p, qq, r = omega[0], omega[1], omega[2]
    out[0] = 0.5 * (-x * p - y * qq - z * r)
    out[1] = 0.5 * (w * p + y * r - z * qq)
    out[2] = 0.5 * (w * qq + z * p - x * r)
    out[3] = 0.5 * (w * r + x * qq - y * p)


# ---- batch kernels: a leading axis of N ---------------------------------------------------


@kernel
def batch_rzyx(angles):
    """(N, 3) [phi, theta, psi] -> (N, 3, 3) R(Theta)."""
    out = np.empty((angles.shape[0], 3, 3))
    for i in range(angles.shape[0]):
        _rzyx(angles[i, 0], angles[i, 1], angles[i, 2], out[i])
    return out


@kernel
def batch_eulerang(eta):
    """(N, 6) eta -> (N, 6, 6) J(eta) of eq. 6."""
    out = np.zeros((eta.shape[0], 6, 6))
    for i in range(eta.shape[0]):
        _rzyx(eta[i, 3], eta[i, 4], eta[i, 5], out[i, :3, :3])
        _tzyx(eta[i, 3], eta[i, 4], out[i, 3:, 3:])
    return out


@kernel
def batch_tzyx(angles):
    """(N, 2) [phi, theta] -> (N, 3, 3) T(Theta)."""
    out = np.empty((angles.shape[0], 3, 3))
    for i in range(angles.shape[0]):
        _tzyx(angles[i, 0], angles[i, 1], out[i])
    return out


@kernel
def batch_euler_to_quaternion(angles):
    """(N, 3) [phi, theta, psi] -> (N, 4) unit quaternions."""
    out = np.empty((angles.shape[0], 4))
    for i in range(angles.shape[0]):
        _euler_to_quaternion(angles[i, 0], angles[i, 1], angles[i, 2], out[i])
    return out


@kernel
def batch_quaternion_to_euler(q):
    """(N, 4) -> (N, 3) [phi, theta, psi]."""
    out = np.empty((q.shape[0], 3))
    for i in range(q.shape[0]):
        _quaternion_to_euler(q[i], out[i])
    return out


@kernel
def batch_quaternion_to_rotation(q):
    """(N, 4) -> (N, 3, 3) rotation matrices body -> NED."""
    out = np.empty((q.shape[0], 3, 3))
    for i in range(q.shape[0]):
        _rotation(q[i], out[i])
    return out


@kernel
def batch_quaternion_rate(q, omega):
    """(N, 4), (N, 3) -> (N, 4) quaternion rates."""
    out = np.empty((q.shape[0], 4))
    for i in range(q.shape[0]):
        _quaternion_rate(q[i], omega[i], out[i])
    return out


# ---- one ship or N: thin wrappers ---------------------------------------------------------


def _angles(*angles: ArrayLike) -> tuple[Array, tuple[int, ...]]:
    """Scalars or equal-shaped arrays of angles -> ((n, len(angles)), their shape)."""
    a = np.asarray(angles, dtype=float)
    return np.ascontiguousarray(a.reshape(len(angles), -1).T), a.shape[1:]


def _rows(a: ArrayLike, width: int) -> tuple[Array, tuple[int, ...]]:
    """(..., width) -> ((n, width) contiguous, the leading shape)."""
    a = np.asarray(a, dtype=float)
    return np.ascontiguousarray(a.reshape(-1, width)), a.shape[:-1]


def Rzyx(phi: ArrayLike, theta: ArrayLike, psi: ArrayLike) -> Array:  # noqa: N802 (Fossen's name)
    """Rotation matrix body -> NED for ZYX Euler angles (eq. 7); arrays of angles give (..., 3, 3)."""
    a, shape = _angles(phi, theta, psi)
    return batch_rzyx(a).reshape(shape + (3, 3))


def Tzyx(phi: ArrayLike, theta: ArrayLike) -> Array:  # noqa: N802 (Fossen's name)
    """Euler-angle rate matrix (eq. 8): Theta_dot = T(Theta) omega. Singular at theta = +-90 deg."""
    a, shape = _angles(phi, theta)
    return batch_tzyx(a).reshape(shape + (3, 3))


def eulerang(eta: ArrayLike) -> Array:
    """J(eta) of eq. 6: eta_dot = J(eta) nu; (6,) -> (6, 6), (N, 6) -> (N, 6, 6)."""
    e, shape = _rows(eta, 6)
    return batch_eulerang(e).reshape(shape + (6, 6))


def euler_to_quaternion(phi: ArrayLike, theta: ArrayLike, psi: ArrayLike) -> Array:
    """Unit quaternion [w, x, y, z] of the ZYX Euler angles."""
    a, shape = _angles(phi, theta, psi)
    return batch_euler_to_quaternion(a).reshape(shape + (4,))


def quaternion_to_euler(quat: ArrayLike) -> Array:
    """ZYX Euler angles [phi, theta, psi] of a unit quaternion [w, x, y, z] (or (N, 4)).

    theta is clipped to [-pi/2, pi/2]; at the singularity phi and psi are not unique.
    """
    q, shape = _rows(quat, 4)
    return batch_quaternion_to_euler(q).reshape(shape + (3,))


def quaternion_to_rotation(quat: ArrayLike) -> Array:
    """Rotation matrix body -> NED of a unit quaternion [w, x, y, z]; (N, 4) gives (N, 3, 3)."""
    q, shape = _rows(quat, 4)
    return batch_quaternion_to_rotation(q).reshape(shape + (3, 3))


def quaternion_rate(quat: ArrayLike, omega: ArrayLike) -> Array:
    """q_dot = 1/2 q (x) [0, omega] for body angular velocity omega = [p, q, r]."""
    q, shape = _rows(quat, 4)
    w, _ = _rows(omega, 3)
    return batch_quaternion_rate(q, w).reshape(shape + (4,))
