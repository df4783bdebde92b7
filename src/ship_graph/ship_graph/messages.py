"""Stamps and message <-> numpy conversions of the graph's messages (odometry, wrenches)."""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from numpy.typing import NDArray

from .topics import BODY_FRAME_ID

Array = NDArray[np.float64]

NS_PER_S = 1_000_000_000


def stamp_to_ns(stamp: Time) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def ns_to_stamp(t_ns: int) -> Time:
    return Time(sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S)


def state_from_odometry(msg: Odometry) -> Array:
    """The plant's 13-state [position NED, quaternion w x y z, nu] from an Odometry message."""
    return state_from_pose_twist(*odometry_pose_twist(msg))


_POSE_TO_STATE = [0, 1, 2, 6, 3, 4, 5]  # position, then the quaternion's w before x y z


def state_from_pose_twist(pose: Array, twist: Array) -> Array:
    """The 13-state from an odometry's pose (position, quaternion x y z w: the message's order)
    and twist (linear, angular), in the plant's frames (NED, FRD) as they are."""
    return np.concatenate((pose[_POSE_TO_STATE], twist))


def odometry_pose_twist(msg: Odometry) -> tuple[Array, Array]:
    """An Odometry's pose (position, quaternion x y z w: the message's order) and twist arrays."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    return np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w]), np.array([v.x, v.y, v.z, w.x, w.y, w.z])


# ENU <- NED and FLU <- FRD (each its own inverse): the half turns between the plant's frames and REP-103's
_NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
_FRD_FLU = np.diag([1.0, -1.0, -1.0])


def _quaternion_to_matrix(w: float, x: float, y: float, z: float) -> Array:
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _matrix_to_quaternion(R: Array) -> Array:
    """[w x y z], w >= 0, of a rotation matrix (Shepperd's method)."""
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    candidates = [trace, R[0, 0], R[1, 1], R[2, 2]]
    i = int(np.argmax(candidates))
    if i == 0:
        w = math.sqrt(1.0 + trace) / 2
        q = [w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)]
    elif i == 1:
        x = math.sqrt(1.0 + 2 * R[0, 0] - trace) / 2
        q = [(R[2, 1] - R[1, 2]) / (4 * x), x, (R[0, 1] + R[1, 0]) / (4 * x), (R[0, 2] + R[2, 0]) / (4 * x)]
    elif i == 2:
        y = math.sqrt(1.0 + 2 * R[1, 1] - trace) / 2
        q = [(R[0, 2] - R[2, 0]) / (4 * y), (R[0, 1] + R[1, 0]) / (4 * y), y, (R[1, 2] + R[2, 1]) / (4 * y)]
    else:
        z = math.sqrt(1.0 + 2 * R[2, 2] - trace) / 2
        q = [(R[1, 0] - R[0, 1]) / (4 * z), (R[0, 2] + R[2, 0]) / (4 * z), (R[1, 2] + R[2, 1]) / (4 * z), z]
    q = np.array(q)
    return -q if q[0] < 0 else q


def state_from_enu_odometry(msg: Odometry) -> Array:
    """The plant's 13-state (NED, FRD) from an Odometry in REP-103 frames (pose ENU, twist FLU),
    as the estimator publishes odometry/filtered."""
    return state_from_enu_pose_twist(*odometry_pose_twist(msg))


def state_from_enu_pose_twist(pose: Array, twist: Array) -> Array:
    """state_from_pose_twist of a pose in ENU and a twist in FLU (REP-103)."""
    qx, qy, qz, qw = pose[3:7]
    R_ned_frd = _NED_ENU @ _quaternion_to_matrix(qw, qx, qy, qz) @ _FRD_FLU
    return np.concatenate(
        [_NED_ENU @ pose[:3], _matrix_to_quaternion(R_ned_frd), _FRD_FLU @ twist[:3], _FRD_FLU @ twist[3:]]
    )


def pose_twist_reader(topic: str):
    """The conversion a controller reads its state_topic's pose and twist with: the plant's odom
    as it is (NED/FRD, bit for bit), odometry/filtered from REP-103 frames."""
    from .topics import FILTERED_ODOM_TOPIC

    return state_from_enu_pose_twist if topic == FILTERED_ODOM_TOPIC else state_from_pose_twist


def state_reader(topic: str):
    """pose_twist_reader's conversion of an Odometry message (the sweep engine's, in-process)."""
    from_arrays = pose_twist_reader(topic)
    return lambda msg: from_arrays(*odometry_pose_twist(msg))


def fill_odometry(msg: Odometry, x: Array) -> Odometry:
    """Write a 13-state into msg (pose in the world frame, twist in the body frame)."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    p.x, p.y, p.z = float(x[0]), float(x[1]), float(x[2])
    q.w, q.x, q.y, q.z = float(x[3]), float(x[4]), float(x[5]), float(x[6])
    v.x, v.y, v.z = float(x[7]), float(x[8]), float(x[9])
    w.x, w.y, w.z = float(x[10]), float(x[11]), float(x[12])
    return msg


def wrench_to_array(msg: WrenchStamped) -> Array:
    f, t = msg.wrench.force, msg.wrench.torque
    return np.array([f.x, f.y, f.z, t.x, t.y, t.z])


def make_wrench(tau: Array, stamp: Time, frame_id: str = BODY_FRAME_ID) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp.sec, stamp.nanosec  # a copy: never alias
    msg.header.frame_id = frame_id
    f, t = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z = float(tau[0]), float(tau[1]), float(tau[2])
    t.x, t.y, t.z = float(tau[3]), float(tau[4]), float(tau[5])
    return msg


def wrench_rejection(msg: WrenchStamped, values: Array, frame_id: str, max_abs: float) -> str | None:
    """Why a wrench (values = wrench_to_array(msg)) must not be applied, or None if it is good."""
    return wrench_values_rejection(msg.header.frame_id, values, frame_id, max_abs)


def wrench_values_rejection(frame: str, values: Array, frame_id: str, max_abs: float) -> str | None:
    """wrench_rejection of a wrench in frame with values."""
    if frame != frame_id:
        return f"frame_id '{frame}' is not '{frame_id}'"
    if np.max(np.abs(values)) <= max_abs:  # False for a NaN too: one test on the accepting path
        return None
    if not all(math.isfinite(v) for v in values):
        return "non-finite component (NaN or Inf)"
    return f"component beyond max_abs_wrench = {max_abs:g}"
