"""The QoS contract of the graph (docs/graph.md, "QoS contract"), checked from outside over real DDS.

Writers and readers of every durability and reliability meet the real plant and
controller processes; each pair matches or is refused as the table of docs/graph.md says.  The
test endpoints are written as a stranger would, with rclpy's QoSProfile only.
"""

from __future__ import annotations

import pytest
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from ship_graph.lifecycle import spin_until

DURABILITY = {"volatile": DurabilityPolicy.VOLATILE, "transient_local": DurabilityPolicy.TRANSIENT_LOCAL}
RELIABILITY = {"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT}
COMBINATIONS = [(d, r) for d in DURABILITY for r in RELIABILITY]


def profile(durability: str, reliability: str) -> QoSProfile:
    return QoSProfile(depth=10, durability=DURABILITY[durability], reliability=RELIABILITY[reliability])


@pytest.fixture
def graph(ros_context, start_node):
    """A plant stepping with its controller; the probe node of the test beside them."""
    plant = start_node("plant", {"duration": 600.0, "startup_timeout": 120.0, "required_inputs": ["control"]})
    controller = start_node("controller", {})
    node = Node("qos_probe", namespace="/ship", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    assert spin_until(executor, lambda: node.count_subscribers("/ship/control/wrench") >= 1, 30.0)
    assert spin_until(executor, lambda: node.count_publishers("/ship/odom") >= 1, 30.0)
    yield node, executor, plant, controller
    executor.shutdown(timeout_sec=1.0)
    node.destroy_node()


def matched(executor, count, expected: bool) -> bool:
    """Wait for a match (expected) or make sure none happens within 2 s (refused)."""
    if expected:
        return spin_until(executor, lambda: count() >= 1, 10.0)
    spin_until(executor, lambda: count() >= 1, 2.0)
    return count() >= 1


@pytest.mark.parametrize("durability,reliability", COMBINATIONS)
def test_writer_of_any_durability_reaches_the_plant_unless_best_effort(graph, durability, reliability):
    node, executor, plant, controller = graph
    pub = node.create_publisher(WrenchStamped, "control/wrench", profile(durability, reliability))
    # the plant reads reliable: a best-effort writer offers less than it asks, and DDS refuses
    expected = reliability == "reliable"
    assert matched(executor, pub.get_subscription_count, expected) == expected
    assert plant.poll() is None and controller.poll() is None  # nobody crashed over a QoS


@pytest.mark.parametrize("durability,reliability", COMBINATIONS)
def test_reader_of_any_qos_hears_the_graph(graph, durability, reliability):
    node, executor, plant, controller = graph
    # odometry, /clock: reliable transient-local writers offer the most, any reader matches
    for msg_type, topic in ((Odometry, "odom"), (Clock, "/clock")):
        sub = node.create_subscription(msg_type, topic, lambda _m: None, profile(durability, reliability))
        assert matched(executor, sub.get_publisher_count, True), topic
    assert plant.poll() is None and controller.poll() is None


@pytest.mark.parametrize("durability,reliability", COMBINATIONS)
def test_odometry_writer_of_any_qos_reaches_the_controller_unless_best_effort(graph, durability, reliability):
    """A second odometry writer matches the controller's reader, and the plant stops the run (exit 8)."""
    node, executor, plant, controller = graph
    pub = node.create_publisher(Odometry, "odom", profile(durability, reliability))
    controller_readers = lambda: sum(  # noqa: E731
        1 for i in node.get_subscriptions_info_by_topic("/ship/odom") if i.node_name == "controller"
    )
    assert spin_until(executor, lambda: controller_readers() == 1, 10.0)
    expected = reliability == "reliable"
    assert matched(executor, pub.get_subscription_count, expected) == expected
    assert spin_until(executor, lambda: plant.poll() is not None, 10.0)  # seen by the graph either way
    assert plant.wait(5.0) == 8 and "another publisher of /ship/odom" in plant.last_lines(5)
