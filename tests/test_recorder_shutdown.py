"""The recorder's shut-down waits for the publishers it records, not for itself.

At the end of a run the recorder keeps taking while a recorded topic still has a publisher
(finish: at most publishers_gone_s, 2 s).  It records /parameter_events, which it publishes
too (every rclpy node does), so its own writer, matched with its own reader, kept every
run's recorder waiting the whole 2 s before it closed the bag.
"""

from __future__ import annotations

from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from ship_graph.lifecycle import spin_until
from ship_recorder.recorder_node import PARAMETER_EVENTS, RecorderNode, _publishers_matched


def test_the_recorders_own_parameter_events_writer_does_not_hold_its_shut_down(ros_context, tmp_path):
    import rclpy

    recorder = RecorderNode(
        context=ros_context,
        parameter_overrides=[Parameter("output_dir", value=str(tmp_path / "bag"))],
    )
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(recorder)
    try:
        events = recorder.topics[PARAMETER_EVENTS].subscription
        # its own writer matched with its own reader: DDS matches within a participant
        assert spin_until(executor, lambda: events.get_publisher_count() == 1, 10.0)
        assert not _publishers_matched(recorder)
        other = rclpy.create_node("another_node", context=ros_context)  # it publishes /parameter_events
        assert spin_until(executor, lambda: events.get_publisher_count() == 2, 10.0)
        assert _publishers_matched(recorder)  # another node's writer: wait for it to leave
        other.destroy_node()
        assert spin_until(executor, lambda: not _publishers_matched(recorder), 10.0)
    finally:
        executor.shutdown(timeout_sec=1.0)
        recorder.destroy_node()
