"""Parameters set on running nodes over DDS: dynamic ones take effect, read-only ones are refused."""

from __future__ import annotations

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
