"""The plant reads a serialized WrenchStamped in place: the same stamp, frame and values as rclpy's."""

import math

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from rclpy.serialization import serialize_message

from ship_graph.messages import make_wrench, parse_wrench_stamped, wrench_to_array


@pytest.mark.parametrize("frame_id", ["", "a", "base_link_frd", "x" * 7, "x" * 8, "é" * 5])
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
