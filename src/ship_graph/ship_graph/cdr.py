"""The lockstep's messages read and written as serialized CDR bytes, without building them in Python.

rclpy hands a subscription raw bytes (`raw=True`) and publishes bytes as they are
(`Publisher.publish(bytes)`); the wire, the bag and every other reader see the same message.
What it saves, measured here (rclpy 7.1, one core): deserializing an Odometry into its Python
classes 136 us, building one 28 us and serializing it 32 us; a WrenchStamped 56 us to
deserialize; a `/clock` message 16 us to build and publish with no reader. Reading or writing
the same fields in place takes 2-5 us. The layouts (XCDR1, as Fast DDS writes them: a 4-byte
encapsulation header, then each field aligned to its size counted from the header's end; the
padding bytes are whatever Fast CDR left in its buffer) are checked against rclpy's own
serialization and deserialization in test_cdr.py.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64MultiArray

from .messages import NS_PER_S, Array, ns_to_stamp, odometry_pose_twist, stamp_to_ns

_CDR_ORDER = {b"\x00\x00": ">", b"\x00\x01": "<"}  # encapsulation kind: CDR big / little endian
_HEADER = 4  # the encapsulation header; alignment counts from its end
_LITTLE_ENDIAN_HEADER = b"\x00\x01\x00\x00"


def _after_string(data, at: int, order: str) -> int:
    """The offset after a CDR string (uint32 length with the NUL, then its bytes) at `at` or at
    the next multiple of 4 after it."""
    at = _aligned(at, 4)
    (length,) = struct.unpack_from(order + "I", data, at)
    return at + 4 + length


def _aligned(at: int, size: int) -> int:
    return _HEADER + ((at - _HEADER + size - 1) & ~(size - 1))


def _little_endian(template) -> bytearray:
    data = bytearray(serialize_message(template))
    if bytes(data[:4]) != _LITTLE_ENDIAN_HEADER:
        raise ValueError("rclpy serialized the template other than little-endian XCDR1")
    return data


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


class WrenchEncoder:
    """A client's geometry_msgs/WrenchStamped in frame_id serialized in place (make_wrench and
    rclpy's serialization cost 17 + 10 us a step, this 3 us)."""

    def __init__(self, frame_id: str) -> None:
        template = WrenchStamped()
        template.header.frame_id = frame_id
        self._buffer = _little_endian(template)
        self._values_at = _aligned(_after_string(self._buffer, 12, "<"), 8)

    def encode(self, t_ns: int, tau: Array) -> bytes:
        """Stamped t_ns (>= 0), force then torque tau (6)."""
        b = self._buffer
        struct.pack_into("<iI", b, 4, t_ns // NS_PER_S, t_ns % NS_PER_S)
        struct.pack_into("<6d", b, self._values_at, *tau[:6])
        return bytes(b)


def parse_wrench_stamped(data: bytes) -> SerializedWrench | None:
    """A serialized (CDR) geometry_msgs/WrenchStamped read without building the message, or None if
    it is not one.

    Deserializing a WrenchStamped into Python costs about 56 us, twice the plant's handling of
    it: a flood of wrenches it only counts and refuses was paid mostly in deserialization.
    Layout: int32 sec, uint32 nanosec, frame_id (uint32 length with the NUL, bytes), 6 float64
    at the next multiple of 8.
    """
    order = _CDR_ORDER.get(bytes(data[:2]))
    if order is None or len(data) < 16:
        return None
    sec, nanosec, length = struct.unpack_from(order + "iII", data, 4)
    end = 16 + length
    values_at = _aligned(end, 8)
    if length == 0 or values_at + 48 > len(data):
        return None
    frame_id = bytes(data[16 : end - 1]).decode("utf-8", errors="replace")
    values = np.frombuffer(data, dtype=order + "f8", count=6, offset=values_at).astype(float)
    return SerializedWrench(sec, nanosec, frame_id, values)


# nav_msgs/Odometry after its header and child_frame_id: pose.pose (position xyz, orientation
# x y z w), pose.covariance (36), twist.twist (linear xyz, angular xyz), twist.covariance (36),
# all float64: one block of 85 at the first multiple of 8 after the strings.
_POSE, _TWIST_AT = 7, 7 + 36
_ODOMETRY_FLOATS = 7 + 36 + 6 + 36


@dataclass(frozen=True)
class OdometrySample:
    """What a client reads of an odometry message: its stamp and the 13-state it carries, in the
    plant's frames [position NED, quaternion w x y z, nu] (OdometryAnswerer converts a REP-103
    odometry/filtered to them)."""

    stamp_ns: int
    state: Array

    @property
    def stamp(self) -> Time:
        return ns_to_stamp(self.stamp_ns)


def _odometry_floats_at(data, order: str) -> int:
    return _aligned(_after_string(data, _after_string(data, 12, order), order), 8)


def parse_odometry(data: bytes) -> tuple[int, Array, Array]:
    """(stamp ns, pose (7: position, quaternion x y z w), twist (6)) of a serialized nav_msgs/Odometry.

    What is not little- or big-endian XCDR1, or too short for its strings, is deserialized by
    rclpy instead (another vendor's encoding reads as it would without this)."""
    order = _CDR_ORDER.get(bytes(data[:2]))
    try:
        if order is None:
            raise ValueError("not XCDR1")
        sec, nanosec = struct.unpack_from(order + "iI", data, 4)
        floats = np.frombuffer(data, order + "f8", _ODOMETRY_FLOATS, _odometry_floats_at(data, order))
    except (ValueError, struct.error):
        msg = deserialize_message(data, Odometry)
        return stamp_to_ns(msg.header.stamp), *odometry_pose_twist(msg)
    floats = floats.astype(float)
    return sec * NS_PER_S + nanosec, floats[:_POSE], floats[_TWIST_AT : _TWIST_AT + 6]


class OdometryEncoder:
    """The plant's odometry serialized in place: a template message's bytes (its frames and
    covariances) with the stamp, pose and twist of each step written into them."""

    def __init__(self, template: Odometry) -> None:
        self._buffer = _little_endian(template)
        self._pose_at = _odometry_floats_at(self._buffer, "<")
        self._twist_at = self._pose_at + 8 * _TWIST_AT

    def encode(self, t_ns: int, x: Array) -> bytes:
        """The template stamped t_ns (>= 0) carrying the 13-state x (position, quaternion w x y z, nu)."""
        b = self._buffer
        struct.pack_into("<iI", b, 4, t_ns // NS_PER_S, t_ns % NS_PER_S)
        struct.pack_into("<7d", b, self._pose_at, x[0], x[1], x[2], x[4], x[5], x[6], x[3])
        struct.pack_into("<6d", b, self._twist_at, *x[7:13])
        return bytes(b)


def encode_clock(t_ns: int) -> bytes:
    """A serialized rosgraph_msgs/Clock of t_ns (>= 0)."""
    return _LITTLE_ENDIAN_HEADER + struct.pack("<iI", t_ns // NS_PER_S, t_ns % NS_PER_S)


class Float64ArrayEncoder:
    """A std_msgs/Float64MultiArray of the template's layout with each call's data, serialized
    without the message (an analysis message: setting .data and publishing cost 6 + 11 us for
    40 values, this 3 us)."""

    def __init__(self, template: Float64MultiArray) -> None:
        empty = Float64MultiArray(layout=template.layout)
        data = _little_endian(empty)
        at = 8  # after the layout's dim count
        for _ in range(struct.unpack_from("<I", data, 4)[0]):
            at = _aligned(_after_string(data, at, "<"), 4) + 8  # label, size, stride
        at = _aligned(at, 4) + 4  # data_offset
        self._prefix = bytes(data[:at])  # then the data's count
        self._pad = bytes(_aligned(at + 4, 8) - (at + 4))

    def encode(self, values) -> bytes:
        values = np.asarray(values, dtype="<f8")
        return self._prefix + struct.pack("<I", values.size) + self._pad + values.tobytes()
