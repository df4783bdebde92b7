"""Stamps and message <-> numpy conversions of the graph's messages (odometry, wrenches)."""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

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
    return wrench_values_rejection(msg.header.frame_id, values, frame_id, max_abs)


@dataclass(frozen=True)
class SerializedWrench:
    """What the plant reads of a serialized geometry_msgs/WrenchStamped (parse_wrench_stamped)."""

    sec: int
    nanosec: int
    frame_id: str
    values: Array  # (6,) force then torque

    @property
    def stamp_ns(self) -> int:
        return self.sec * NS_PER_S + self.nanosec


_CDR_ORDER = {b"\x00\x00": ">", b"\x00\x01": "<"}  # encapsulation kind: CDR big / little endian


def parse_wrench_stamped(data: bytes) -> SerializedWrench | None:
    """A serialized (CDR) geometry_msgs/WrenchStamped read without building the message, or None if
    it is not one.

    Deserializing a WrenchStamped into Python costs about 56 us, twice the plant's handling of
    it: a flood of wrenches it only counts and refuses was paid mostly in deserialization.
    Layout (XCDR1, aligned from the end of the 4-byte encapsulation header): int32 sec, uint32
    nanosec, frame_id (uint32 length with the NUL, bytes), 6 float64 at the next multiple of 8.
    """
    order = _CDR_ORDER.get(bytes(data[:2]))
    if order is None or len(data) < 16:
        return None
    sec, nanosec, length = struct.unpack_from(order + "iII", data, 4)
    end = 16 + length
    values_at = 4 + ((end - 4 + 7) & ~7)
    if length == 0 or values_at + 48 > len(data):
        return None
    frame_id = bytes(data[16 : end - 1]).decode("utf-8", errors="replace")
    values = np.frombuffer(data, dtype=order + "f8", count=6, offset=values_at).astype(float)
    return SerializedWrench(sec, nanosec, frame_id, values)


def wrench_values_rejection(frame: str, values: Array, frame_id: str, max_abs: float) -> str | None:
    """wrench_rejection of a wrench in frame with values."""
    if frame != frame_id:
        return f"frame_id '{frame}' is not '{frame_id}'"
    if not all(math.isfinite(v) for v in values):
        return "non-finite component (NaN or Inf)"
    if np.max(np.abs(values)) > max_abs:
        return f"component beyond max_abs_wrench = {max_abs:g}"
    return None
