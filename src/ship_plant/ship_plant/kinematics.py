"""Rigid-body kinematics in Fossen's notation (NED world frame, FRD body frame).

eta = [x, y, z, phi, theta, psi] (position in NED, ZYX Euler angles),
nu = [u, v, w, p, q, r] (body-frame linear and angular velocity).
Quaternions are [w, x, y, z] (scalar first), rotating body vectors into NED.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def skew(a: ArrayLike) -> Array:
    """S(a) with S(a) b = a x b."""
    x, y, z = np.asarray(a, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def Rzyx(phi: float, theta: float, psi: float) -> Array:  # noqa: N802 (Fossen's name)
    """Rotation matrix body -> NED for ZYX Euler angles (eq. 7)."""
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cpsi, spsi = np.cos(psi), np.sin(psi)
    return np.array(
        [
            [cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
            [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
            [-sth, cth * sphi, cth * cphi],
        ]
    )


def Tzyx(phi: float, theta: float) -> Array:  # noqa: N802 (Fossen's name)
    """Euler-angle rate matrix (eq. 8): Theta_dot = T(Theta) omega. Singular at theta = +-90 deg."""
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, tth = np.cos(theta), np.tan(theta)
    return np.array(
        [
            [1.0, sphi * tth, cphi * tth],
            [0.0, cphi, -sphi],
            [0.0, sphi / cth, cphi / cth],
        ]
    )


def eulerang(eta: ArrayLike) -> Array:
    """J(eta) of eq. 6: eta_dot = J(eta) nu."""
    eta = np.asarray(eta, dtype=float)
    J = np.zeros((6, 6))
    J[:3, :3] = Rzyx(eta[3], eta[4], eta[5])
    J[3:, 3:] = Tzyx(eta[3], eta[4])
    return J


def euler_to_quaternion(phi: float, theta: float, psi: float) -> Array:
    """Unit quaternion [w, x, y, z] of the ZYX Euler angles."""
    cr, sr = np.cos(phi / 2), np.sin(phi / 2)
    cp, sp = np.cos(theta / 2), np.sin(theta / 2)
    cy, sy = np.cos(psi / 2), np.sin(psi / 2)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


def quaternion_to_euler(quat: ArrayLike) -> Array:
    """ZYX Euler angles [phi, theta, psi] of a unit quaternion [w, x, y, z].

    theta is clipped to [-pi/2, pi/2]; at the singularity phi and psi are not unique.
    """
    w, x, y, z = np.asarray(quat, dtype=float)
    phi = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    theta = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    psi = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.array([phi, theta, psi])


def quaternion_to_rotation(quat: ArrayLike) -> Array:
    """Rotation matrix body -> NED of a unit quaternion [w, x, y, z]."""
    w, x, y, z = np.asarray(quat, dtype=float)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_rate(quat: ArrayLike, omega: ArrayLike) -> Array:
    """q_dot = 1/2 q (x) [0, omega] for body angular velocity omega = [p, q, r]."""
    w, x, y, z = np.asarray(quat, dtype=float)
    p, q, r = np.asarray(omega, dtype=float)
    return 0.5 * np.array(
        [
            -x * p - y * q - z * r,
            w * p + y * r - z * q,
            w * q + z * p - x * r,
            w * r + x * q - y * p,
        ]
    )
