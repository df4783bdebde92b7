"""The lockstep's messages read and written in place (ship_graph.cdr): byte for byte rclpy's own."""

import math

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from hypothesis import given
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from ship_graph.cdr import (
    Float64ArrayEncoder,
    OdometryEncoder,
    WrenchEncoder,
    encode_clock,
    parse_odometry,
    parse_wrench_stamped,
)
from ship_graph.messages import (
    NS_PER_S,
    fill_odometry,
    make_wrench,
    ns_to_stamp,
    odometry_pose_twist,
    state_from_odometry,
    wrench_to_array,
)

FRAMES = ["", "a", "odom", "world_ned", "x" * 7, "x" * 8, "é" * 5]


@pytest.mark.parametrize("frame_id", FRAMES)
@pytest.mark.parametrize("sec", [0, 3, -1, 2**31 - 1])
def test_a_serialized_wrench_reads_as_rclpy_deserializes_it(frame_id, sec):
    msg = make_wrench(np.array([1.5, -2.0, math.nan, math.inf, 1e300, -0.0]), WrenchStamped().header.stamp)
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, 999_999_999
    msg.header.frame_id = frame_id
    read = parse_wrench_stamped(serialize_message(msg))
    assert (read.sec, read.nanosec, read.frame_id) == (sec, 999_999_999, frame_id)
    assert read.stamp_ns == sec * 1_000_000_000 + 999_999_999
    np.testing.assert_array_equal(read.values, wrench_to_array(msg))


@pytest.mark.parametrize(
    "data", [b"", b"\x00\x01\x00\x00", b"\x07\x07\x00\x00" + bytes(60), b"\x00\x01\x00\x00" + bytes(20)]
)
def test_what_is_not_a_serialized_wrench_reads_as_none(data):
    assert parse_wrench_stamped(data) is None


values = st.floats(allow_nan=True, allow_infinity=True)


def _odometry(frame_id: str, child: str, t_ns: int, x) -> Odometry:
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = frame_id, child
    msg.pose.covariance[0], msg.twist.covariance[35] = 0.25, 4.0  # a template's constants stay
    msg.header.stamp = ns_to_stamp(t_ns)
    return fill_odometry(msg, x)


@pytest.mark.parametrize("child", FRAMES)
@pytest.mark.parametrize("frame_id", FRAMES)
def test_odometry_encoded_in_place_is_the_message_rclpy_serializes(frame_id, child):
    """The same length and every field equal (the alignment padding is whatever Fast CDR left)."""
    rng = np.random.default_rng(len(frame_id) * 10 + len(child))
    encoder = OdometryEncoder(_odometry(frame_id, child, 0, np.zeros(13)))
    for t_ns in (0, 10_000_000, 2**31 * NS_PER_S - 1):
        x = rng.normal(size=13) * 10.0 ** rng.integers(-300, 300, 13)
        want = _odometry(frame_id, child, t_ns, x)
        data = encoder.encode(t_ns, x)
        assert len(data) == len(serialize_message(want))
        assert deserialize_message(data, Odometry) == want


@given(st.lists(values, min_size=13, max_size=13), st.integers(0, 2**31 * NS_PER_S - 1))
def test_odometry_read_in_place_is_what_rclpy_deserializes(x, t_ns):
    data = serialize_message(_odometry("world_ned", "base_link_frd", t_ns, x))
    stamp_ns, pose, twist = parse_odometry(data)
    msg = deserialize_message(data, Odometry)
    assert stamp_ns == t_ns
    want_pose, want_twist = odometry_pose_twist(msg)
    np.testing.assert_array_equal(pose, want_pose)
    np.testing.assert_array_equal(twist, want_twist)
    np.testing.assert_array_equal(
        np.array([*pose[:3], pose[6], *pose[3:6], *twist]), state_from_odometry(msg)
    )


def test_odometry_in_big_endian_cdr_reads_the_same():
    """Another vendor's big-endian CDR (the encapsulation header says so) reads as Fast DDS's."""
    x = np.arange(13.0) + 0.5
    little = serialize_message(_odometry("odom", "base_link", 7 * NS_PER_S + 5, x))
    big = bytearray(b"\x00\x00\x00\x00" + little[4:])
    for at, fmt in ((4, "iI"), (12, "I")):  # the stamp and the first string's length
        n = len(fmt) * 4
        big[at : at + n] = np.frombuffer(little[at : at + n], "<u4").astype(">u4").tobytes()
    child_at = 16 + int(np.frombuffer(little[12:16], "<u4")[0])
    child_at = 4 + ((child_at - 4 + 3) & ~3)
    big[child_at : child_at + 4] = (
        np.frombuffer(little[child_at : child_at + 4], "<u4").astype(">u4").tobytes()
    )
    floats_at = len(little) - 85 * 8
    big[floats_at:] = np.frombuffer(little[floats_at:], "<f8").astype(">f8").tobytes()
    assert parse_odometry(bytes(big))[0] == 7 * NS_PER_S + 5
    np.testing.assert_array_equal(parse_odometry(bytes(big))[1], parse_odometry(little)[1])
    np.testing.assert_array_equal(parse_odometry(bytes(big))[2], parse_odometry(little)[2])


def test_a_truncated_odometry_is_refused_not_read_as_garbage():
    data = serialize_message(_odometry("odom", "base_link", 3, np.ones(13)))
    with pytest.raises(Exception):  # noqa: B017, PT011 (rclpy's own error, from its fallback)
        parse_odometry(data[:200])


@given(st.integers(0, 2**31 * NS_PER_S - 1))
def test_clock_encoded_in_place_is_rclpys_serialization(t_ns):
    assert encode_clock(t_ns) == serialize_message(Clock(clock=ns_to_stamp(t_ns)))


@pytest.mark.parametrize("frame_id", FRAMES)
def test_a_wrench_encoded_in_place_is_the_message_make_wrench_gives(frame_id):
    encoder = WrenchEncoder(frame_id)
    for t_ns, tau in (
        (0, np.zeros(6)),
        (2**31 * NS_PER_S - 1, np.array([1.5, -2.0, 1e300, -0.0, 3.0, -7.25])),
    ):
        want = make_wrench(tau, ns_to_stamp(t_ns), frame_id)
        data = encoder.encode(t_ns, tau)
        assert len(data) == len(serialize_message(want))
        assert deserialize_message(data, WrenchStamped) == want
        np.testing.assert_array_equal(parse_wrench_stamped(data).values, tau)


@pytest.mark.parametrize("labels", [[], ["t"], ["a,b,c"], ["ab", "t,x"], ["é" * 3, "x" * 8, "y" * 5]])
@pytest.mark.parametrize("n", [0, 1, 2, 13, 40])
def test_a_float64_array_encoded_in_place_is_the_message_rclpy_serializes(labels, n):
    template = Float64MultiArray()
    template.layout.dim = [MultiArrayDimension(label=label, size=n, stride=n) for label in labels]
    template.layout.data_offset = 3
    values = np.linspace(-1e6, 1e6, n) + 0.125
    want = Float64MultiArray(layout=template.layout, data=values.tolist())
    data = Float64ArrayEncoder(template).encode(values.tolist())
    assert len(data) == len(serialize_message(want))
    assert deserialize_message(data, Float64MultiArray) == want
