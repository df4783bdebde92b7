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
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    return np.array([p.x, p.y, p.z, q.w, q.x, q.y, q.z, v.x, v.y, v.z, w.x, w.y, w.z])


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
    if msg.header.frame_id != frame_id:
        return f"frame_id '{msg.header.frame_id}' is not '{frame_id}'"
    if not all(math.isfinite(v) for v in values):
        return "non-finite component (NaN or Inf)"
    if np.max(np.abs(values)) > max_abs:
        return f"component beyond max_abs_wrench = {max_abs:g}"
    return None
