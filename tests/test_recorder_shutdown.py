"""The recorder's shut-down waits for the run's publishers it records, not for itself or strangers.

At the end of a run the recorder keeps taking while a node of the run still publishes a
recorded topic (finish: at most publishers_gone_s, 2 s).  It records /parameter_events,
which every rclpy node publishes: counted by matched writers, its own writer there kept
every run's recorder waiting the whole 2 s before it closed the bag, and so did any other
node on the domain (a user's listener added 2.0 s to the end of each run, measured).
"""

from __future__ import annotations

from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from ship_graph.lifecycle import spin_until
from ship_recorder.recorder_node import PARAMETER_EVENTS, RecorderNode, _publishers_matched


def test_only_the_runs_own_nodes_hold_the_recorders_shut_down(ros_context, tmp_path):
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
        assert not _publishers_matched(recorder)  # not a node of the run: not waited for
        # a client of the run (the recorder's default clients: controller, disturbance)
        client = rclpy.create_node("controller", namespace=recorder.get_namespace(), context=ros_context)
        assert spin_until(executor, lambda: _publishers_matched(recorder), 10.0)
        client.destroy_node()
        assert spin_until(executor, lambda: not _publishers_matched(recorder), 10.0)
        stranger.destroy_node()
    finally:
        executor.shutdown(timeout_sec=1.0)
        recorder.destroy_node()
