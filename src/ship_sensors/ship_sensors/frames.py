"""The frame conventions: the plant's NED world / FRD body, and REP-103's ENU world / FLU body.

The plant (Fossen) works in NED and FRD; ROS's sensor messages (REP-103, REP-145) and
robot_localization expect ENU and FLU.  Both changes are half turns:
- ENU <- NED: x_enu = y_ned, y_enu = x_ned, z_enu = -z_ned (a half turn about (1, 1, 0)/sqrt 2);
- FLU <- FRD: x_flu = x_frd, y_flu = -y_frd, z_flu = -z_frd (a half turn about x).
Quaternions are [w, x, y, z], Hamilton, rotating child vectors into the parent frame.
"""

from __future__ import annotations

import math

import numpy as np

S = 1.0 / math.sqrt(2.0)
Q_ENU_NED = np.array([0.0, S, S, 0.0])  # NED vectors into ENU
Q_FRD_FLU = np.array([0.0, 1.0, 0.0, 0.0])  # FLU vectors into FRD (its own inverse up to sign)
NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # its own inverse
FRD_TO_FLU = np.diag([1.0, -1.0, -1.0])  # its own inverse
GRAVITY = 9.80665  # m/s^2, standard gravity (CGPM 1901)


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def canonical(q: np.ndarray) -> np.ndarray:
    """q with w >= 0 (q and -q are one rotation), unit length."""
    q = q / np.linalg.norm(q)
    return -q if q[0] < 0 else q


def q_enu_flu(q_ned_frd: np.ndarray) -> np.ndarray:
    """The body's orientation in REP-103 frames from the plant's."""
    return canonical(quaternion_multiply(quaternion_multiply(Q_ENU_NED, q_ned_frd), Q_FRD_FLU))


def q_ned_frd(q_enu_flu_: np.ndarray) -> np.ndarray:
    """The inverse of q_enu_flu."""
    q_ned_enu = Q_ENU_NED * np.array([1.0, -1.0, -1.0, -1.0])
    return canonical(quaternion_multiply(quaternion_multiply(q_ned_enu, q_enu_flu_), Q_FRD_FLU))


def rotation(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of a unit quaternion [w, x, y, z]."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def euler_zyx(q: np.ndarray) -> np.ndarray:
    """[roll, pitch, yaw] (ZYX) of a unit quaternion."""
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


def quaternion_zyx(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


def yaw_enu_from_ned(yaw_ned: float) -> float:
    """Heading (from north, clockwise) as REP-103's yaw (from east, counter-clockwise), in (-pi, pi]."""
    return wrap(math.pi / 2 - yaw_ned)


def wrap(angle: float) -> float:
    """angle in (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2 * math.pi)
