"""Parameters set on running nodes over DDS: dynamic ones take effect, read-only ones are refused."""

from __future__ import annotations

import time

import numpy as np
import pytest
from lockstep_client import LockstepClient
from nav_msgs.msg import Odometry
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter

from ship_graph.messages import wrench_to_array


@pytest.fixture
def probe(ros_context):
    """A stand-in plant (the only odometry publisher) and a listener, in the test process."""
    node = Node("probe_plant", namespace="/ship", context=ros_context)
    client = LockstepClient(ros_context, control=None)
    yield node, client
    client.close()
    node.destroy_node()


def set_parameter(client: LockstepClient, node_name: str, name: str, value):
    service = client.node.create_client(SetParameters, f"/ship/{node_name}/set_parameters")
    assert service.wait_for_service(timeout_sec=20.0)
    future = service.call_async(
        SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    )
    assert client.spin_until(future.done, 10.0)
    return future.result().results[0]


def publish_odom(node, publisher, k: int) -> None:
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = "world_ned", "base_link_frd"
    msg.header.stamp.nanosec = k * 10_000_000
    msg.pose.pose.orientation.w = 1.0  # at rest, heading north
    publisher.publish(msg)


def answer(client, node, publisher, heard, k: int) -> np.ndarray:
    before = len(heard)
    publish_odom(node, publisher, k)
    assert client.spin_until(lambda: len(heard) > before, 10.0)
    return wrench_to_array(heard[-1])


def test_wind_speed_takes_effect_and_wave_height_is_read_only(probe, start_node):
    node, client = probe
    odom = node.create_publisher(Odometry, "odom", 10)
    heard = client.listen("disturbance/wrench")  # waves off: the wind wrench alone
    disturbance = start_node(
        "disturbance",
        {"wind": {"speed": 10.0, "direction": 90.0, "gust_std": 0.0}, "waves": {"mode": "none"}},
    )
    assert client.wait_for_talkers(30.0), disturbance.last_lines()
    assert client.spin_until(lambda: odom.get_subscription_count() >= 2, 30.0)
    before = answer(client, node, odom, heard, 0)
    result = set_parameter(client, "disturbance", "wind.speed", 20.0)
    assert result.successful, result.reason
    after = answer(client, node, odom, heard, 1)
    # a ship at rest: the load goes with the square of the wind speed
    assert after[1] == pytest.approx(4.0 * before[1], rel=1e-9) and abs(before[1]) > 100.0
    refused = set_parameter(client, "disturbance", "waves.height", 1.0)
    assert not refused.successful and "read-only" in refused.reason.lower()
    out_of_range = set_parameter(client, "disturbance", "wind.speed", 500.0)
    assert not out_of_range.successful
    assert answer(client, node, odom, heard, 2)[1] == pytest.approx(after[1], rel=1e-9)


def test_controller_gain_is_dynamic_and_constraints_are_read_only(probe, start_node):
    _, client = probe
    controller = start_node("controller", {})
    ok = set_parameter(client, "controller", "compensation.k", 5.0)
    assert ok.successful, (ok.reason, controller.last_lines())
    assert "parameters set: compensation.k = 5.0" in controller.last_lines(5)
    refused = set_parameter(client, "controller", "constraints.roll.alpha", 9.0)
    assert not refused.successful and "read-only" in refused.reason.lower()


def test_a_live_parameter_change_is_in_the_bag(tmp_path):
    # ship-sim's live sets (and `ros2 param set`) reach the nodes as services; the change is
    # written into the bag from /parameter_events, the declarations at start are not.
    import threading

    import rclpy
    from rosbags.highlevel import AnyReader

    from ship_bringup.runner import run
    from ship_bringup.scenario import load_scenario

    results = []

    def set_wind(_processes, domain_id):
        def worker():
            context = rclpy.Context()
            rclpy.init(context=context, domain_id=domain_id)
            try:
                node = Node("operator", context=context)
                service = node.create_client(SetParameters, "/ship/disturbance/set_parameters")
                if not service.wait_for_service(timeout_sec=20.0):
                    results.append("no service")
                    return
                future = service.call_async(
                    SetParameters.Request(parameters=[Parameter("wind.speed", value=12.5).to_parameter_msg()])
                )
                executor = rclpy.executors.SingleThreadedExecutor(context=context)
                executor.add_node(node)
                deadline = time.monotonic() + 10.0
                while not future.done() and time.monotonic() < deadline:
                    executor.spin_once(timeout_sec=0.05)
                results.append(future.result().results[0].successful if future.done() else "no answer")
            finally:
                context.try_shutdown()

        threading.Thread(target=worker, daemon=True).start()

    scenario = load_scenario("paper_uncertain_compensated")
    result = run(scenario, tmp_path / "run", duration=4.0, realtime=True, on_started=set_wind)
    assert result.ok, result.failures
    assert results == [True]
    with AnyReader([tmp_path / "run" / "bag"]) as reader:
        events = [
            reader.deserialize(raw, c.msgtype)
            for c, _, raw in reader.messages()
            if c.topic == "/parameter_events"
        ]
    changes = [(e.node, p.name, p.value.double_value) for e in events for p in e.changed_parameters]
    assert changes == [("/ship/disturbance", "wind.speed", 12.5)], changes
    assert all(not e.new_parameters for e in events)  # the declarations at start are not written
