"""The recorder's shut-down waits for the run's publishers it records, not for itself or strangers.

At the end of a run the recorder keeps taking while a recorded topic still has a publisher
(finish: at most publishers_gone_s, 2 s).  It records /parameter_events, which every rclpy
node publishes: counted there, its own writer kept every run's recorder waiting the whole
2 s before it closed the bag, and so did any other node on the domain (a user's /clock
listener added 2.0 s to the end of each run, measured).
"""

from __future__ import annotations

from geometry_msgs.msg import WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from ship_graph.lifecycle import spin_until
from ship_recorder.recorder_node import PARAMETER_EVENTS, RecorderNode, _publishers_matched


def test_only_publishers_of_the_runs_topics_hold_the_recorders_shut_down(ros_context, tmp_path):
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
        stranger = rclpy.create_node("listener", context=ros_context)  # publishes /parameter_events
        assert spin_until(executor, lambda: events.get_publisher_count() == 2, 10.0)
        assert not _publishers_matched(recorder)  # not a topic of the run: not waited for
        # a controller's wrench, as a stranger writes it (ROS's default QoS)
        client = rclpy.create_node("controller", namespace=recorder.get_namespace(), context=ros_context)
        client.create_publisher(WrenchStamped, "control/wrench", 10)
        assert spin_until(
            executor, lambda: recorder.record("control/wrench", "geometry_msgs/msg/WrenchStamped"), 10.0
        )
        assert spin_until(executor, lambda: _publishers_matched(recorder), 10.0)
        client.destroy_node()
        assert spin_until(executor, lambda: not _publishers_matched(recorder), 10.0)
        stranger.destroy_node()
    finally:
        executor.shutdown(timeout_sec=1.0)
        recorder.destroy_node()
