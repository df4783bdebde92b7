"""ship_graph.messages: stamps and the message <-> numpy conversions, on real message objects (no DDS)."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import WrenchStamped
from hypothesis import given
from hypothesis import strategies as st
from nav_msgs.msg import Odometry

from ship_graph.messages import (
    NS_PER_S,
    fill_odometry,
    make_wrench,
    ns_to_stamp,
    stamp_to_ns,
    state_from_odometry,
    wrench_rejection,
    wrench_to_array,
)
from ship_graph.topics import BODY_FRAME_ID

finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(st.integers(0, 2**31 * NS_PER_S - 1))
def test_a_stamp_round_trips_to_the_nanosecond(t_ns):
    stamp = ns_to_stamp(t_ns)
    assert 0 <= stamp.nanosec < NS_PER_S
    assert stamp_to_ns(stamp) == t_ns


@given(st.lists(finite, min_size=13, max_size=13))
def test_odometry_carries_the_13_state_exactly(values):
    x = np.array(values)
    assert np.array_equal(state_from_odometry(fill_odometry(Odometry(), x)), x)


@given(st.lists(finite, min_size=6, max_size=6), st.integers(0, 10**12))
def test_a_wrench_carries_tau_and_a_copy_of_the_stamp(values, t_ns):
    stamp = ns_to_stamp(t_ns)
    msg = make_wrench(np.array(values), stamp)
    assert np.array_equal(wrench_to_array(msg), np.array(values))
    assert msg.header.frame_id == BODY_FRAME_ID
    stamp.sec += 1  # the message keeps its own stamp
    assert stamp_to_ns(msg.header.stamp) == t_ns


def test_the_plant_rejects_a_wrench_for_its_frame_its_finiteness_and_its_size():
    good = make_wrench(np.ones(6), ns_to_stamp(0))
    assert wrench_rejection(good, wrench_to_array(good), BODY_FRAME_ID, 10.0) is None
    other = WrenchStamped()
    other.header.frame_id = "base_link"
    assert "frame_id 'base_link'" in wrench_rejection(other, np.zeros(6), BODY_FRAME_ID, 10.0)
    nan = make_wrench(np.array([np.nan, 0, 0, 0, 0, 0]), ns_to_stamp(0))
    assert "non-finite" in wrench_rejection(nan, wrench_to_array(nan), BODY_FRAME_ID, 10.0)
    big = make_wrench(np.array([0, 0, 0, 0, 0, 11.0]), ns_to_stamp(0))
    assert "max_abs_wrench = 10" in wrench_rejection(big, wrench_to_array(big), BODY_FRAME_ID, 10.0)
