"""The plant with control_input 'actuators', driven as a VRX user drives a WAM-V.

The client is what a stranger writes: a plain rclpy node with ROS's default QoS, one
std_msgs/Float64 publisher per thrust and angle topic (thrusters/<name>/thrust,
thrusters/<name>/pos), none of the project's QoS constants.  The plant's delivered values
are checked against the actuator model (ship_plant.actuators) replayed on the commands.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from ship_graph.lifecycle import spin_until
from ship_graph.messages import stamp_to_ns
from ship_plant.actuators import load_actuator_set

DT = 0.05
ACTUATORS = load_actuator_set()


def command_for(channel, k: int) -> float:
    """Step k's command: thrust 1.5 x its maximum (the plant must clip it), angles 0.1 rad."""
    return 1.5 * channel.maximum if channel.quantity == "thrust" else 0.1


class VrxStyleClient:
    """Answers each odometry with one Float64 per actuator topic (command(channel, k))."""

    def __init__(
        self, context, command=command_for, skip: str | None = None, types=None, second=None
    ) -> None:
        """skip: a topic not published; types: {topic: message type} instead of Float64;
        second(channel, k): a second command published right after each first one."""
        self.node = Node("vrx_style_driver", namespace="/ship", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.command, self.second = command, second
        self.pubs = {
            c: self.node.create_publisher((types or {}).get(c.topic, Float64), c.topic, 10)
            for c in ACTUATORS.channels
            if c.topic != skip
        }
        self.odom: list[Odometry] = []
        self.delivered: list[JointState] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.node.create_subscription(Odometry, "odom", self._on_odom, 10)
        self.node.create_subscription(JointState, "actuators/delivered", self.delivered.append, 1000)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, 10)

    def _on_odom(self, msg: Odometry) -> None:
        k = len(self.odom)
        self.odom.append(msg)
        for channel, pub in self.pubs.items():
            pub.publish(pub.msg_type(data=float(self.command(channel, k))))
            if self.second is not None:
                pub.publish(pub.msg_type(data=float(self.second(channel, k))))

    def spin_until(self, done, timeout: float) -> bool:
        return spin_until(self.executor, done, timeout)

    def final_diagnostics(self) -> dict[str, str]:
        for msg in reversed(self.diagnostics):
            values = {kv.key: kv.value for kv in msg.status[0].values}
            if "exit_code" in values:
                return values
        return {}

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


@pytest.fixture
def client_factory(ros_context):
    clients = []

    def make(**kwargs):
        clients.append(VrxStyleClient(ros_context, **kwargs))
        return clients[-1]

    yield make
    for c in clients:
        c.close()


def plant_params(**overrides):
    return {
        "dt": DT,
        "duration": 2.0,
        "control_input": "actuators",
        "required_inputs": ["control"],
        "input_timeout": 5.0,
        "startup_timeout": 20.0,
        "initial_velocity": [2.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    } | overrides


def run_to_end(client, plant, timeout=60.0) -> int:
    assert client.spin_until(lambda: plant.poll() is not None, timeout), plant.last_lines()
    client.spin_until(lambda: bool(client.final_diagnostics()), 2.0)
    return plant.wait(5.0)


def joint_values(msg: JointState) -> np.ndarray:
    """The delivered values in the order of ACTUATORS.channels (thrust: effort, angle: position)."""
    index = {name: i for i, name in enumerate(msg.name)}
    return np.array(
        [
            (msg.effort if c.quantity == "thrust" else msg.position)[index[c.actuator]]
            for c in ACTUATORS.channels
        ]
    )


def test_commands_go_through_each_actuators_lag_rate_limit_and_bounds(start_node, client_factory):
    client = client_factory()
    plant = start_node("plant", plant_params())
    assert run_to_end(client, plant) == 0, plant.last_lines()
    steps = round(2.0 / DT)
    assert len(client.delivered) == steps
    assert [stamp_to_ns(m.header.stamp) for m in client.delivered] == [
        round(k * DT * 1e9) for k in range(steps)
    ]
    expected = ACTUATORS.initial()
    lows = np.array([c.minimum for c in ACTUATORS.channels])
    highs = np.array([c.maximum for c in ACTUATORS.channels])
    for k, msg in enumerate(client.delivered):
        commands = np.array([command_for(c, k) for c in ACTUATORS.channels])
        expected = ACTUATORS.respond(expected, commands, DT)
        np.testing.assert_allclose(joint_values(msg), expected, rtol=0, atol=1e-12, err_msg=f"step {k}")
        assert np.all(joint_values(msg) >= lows) and np.all(joint_values(msg) <= highs)
    final = client.final_diagnostics()
    for c in ACTUATORS.channels:
        name = f"{c.actuator}_{c.quantity}"
        assert int(final[f"{name}_accepted"]) == steps
        assert int(final[f"{name}_clipped"]) == (steps if c.quantity == "thrust" and c.maximum > 0 else 0)


def poison_for(channel, k: int) -> float:
    """A second command unlike the first: full astern, or the rudder hard the other way."""
    return channel.minimum if channel.quantity == "thrust" else -0.3


def test_a_second_command_in_a_step_is_a_counted_duplicate_not_the_next_steps(start_node, client_factory):
    """A stranger's client answers each odometry twice on every topic, the second a poison: the
    first command of each step is applied, every second one counted in /diagnostics, none
    taken for the next step.  Before: a second command the plant had not taken when it stepped
    was the next step's first, and from then on every command was a step late (the poison
    applied in 39 of 40 steps)."""
    client = client_factory(second=poison_for)
    plant = start_node("plant", plant_params())
    assert run_to_end(client, plant) == 0, plant.last_lines()
    steps = round(2.0 / DT)
    assert len(client.delivered) == steps
    expected = ACTUATORS.initial()
    poisoned = []
    for k, msg in enumerate(client.delivered):
        expected = ACTUATORS.respond(expected, np.array([command_for(c, k) for c in ACTUATORS.channels]), DT)
        if not np.allclose(joint_values(msg), expected, rtol=0, atol=1e-12):
            poisoned.append(k)
            expected = joint_values(msg)  # from here on, against what was delivered
    final = client.final_diagnostics()
    names = [f"{c.actuator}_{c.quantity}" for c in ACTUATORS.channels]
    counts = {n: (int(final[f"{n}_accepted"]), int(final[f"{n}_duplicates"])) for n in names}
    print(f"steps a second command reached: {len(poisoned)} of {steps}; (accepted, duplicates) {counts}")
    assert not poisoned, (poisoned, counts)
    assert all(counted == (steps, steps) for counted in counts.values()), counts
    assert "second command for step" in plant.last_lines(200)


def test_a_non_finite_command_is_rejected_by_name_and_the_run_goes_on(start_node, client_factory):
    bad = ACTUATORS.channels[0]

    def command(channel, k):
        return math.nan if channel is bad and k == 5 else command_for(channel, k)

    client = client_factory(command=command)
    plant = start_node("plant", plant_params(input_timeout=0.5))
    assert run_to_end(client, plant) == 0, plant.last_lines()
    final = client.final_diagnostics()
    name = f"{bad.actuator}_{bad.quantity}"
    assert final[f"{name}_rejected_non-finite"] == "1"
    assert final[f"{name}_missing"] == "1"  # the step waited, then held the last command
    log = plant.last_lines(200)
    assert f"/ship/{bad.topic}" in log and "not finite" in log


def test_a_missing_actuator_topic_is_named_when_the_graph_does_not_connect(start_node, client_factory):
    missing = ACTUATORS.channels[-1].topic
    client = client_factory(skip=missing)
    plant = start_node("plant", plant_params(startup_timeout=3.0))
    assert client.spin_until(lambda: plant.poll() is not None, 30.0), plant.last_lines()
    assert plant.wait(5.0) == 3
    assert f"no node publishes /ship/{missing} and subscribes /ship/odom" in plant.last_lines(50)


def test_a_command_publisher_of_the_wrong_type_is_named_as_a_type_mismatch(start_node, client_factory):
    from std_msgs.msg import Float32

    wrong = ACTUATORS.channels[0].topic
    client = client_factory(types={wrong: Float32})
    plant = start_node("plant", plant_params(startup_timeout=3.0))
    assert client.spin_until(lambda: plant.poll() is not None, 30.0), plant.last_lines()
    assert plant.wait(5.0) == 3
    log = plant.last_lines(50)
    assert f"/ship/vrx_style_driver publish(es) /ship/{wrong} as std_msgs/msg/Float32" in log, log
    assert "type mismatch: the plant takes std_msgs/msg/Float64" in log, log
    assert "incompatible QoS" not in log, log
