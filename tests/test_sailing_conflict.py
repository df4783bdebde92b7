"""The controller node, in-process, on near-conflicting constraints (roll + path + surge + zero
sway) and with a path group: a bounded force, a throttled warning, /diagnostics that say so,
the conditioning and residual in the control/analysis message."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64MultiArray

from ship_controller.controller_node import ControllerNode
from ship_graph.cdr import OdometrySample, parse_wrench_stamped
from ship_graph.messages import NS_PER_S
from ship_plant.dynamics import ShipModel, make_state
from ship_plant.integration import rk4_step, state_to_eta
from ship_plant.vessel import load_vessel

DT_NS = 10_000_000


class Captured:
    """Stands in for a publisher or the logger: keeps what it is given."""

    def __init__(self) -> None:
        self.calls: list[tuple[tuple, dict]] = []

    def publish(self, msg) -> None:
        self.calls.append(((msg,), {}))

    def warning(self, *args, **kwargs) -> None:
        self.calls.append((args, kwargs))

    def info(self, *args, **kwargs) -> None:
        pass

    error = info


def make_node(ros_context, parameters: dict[str, object]) -> ControllerNode:
    overrides = [Parameter(name, value=value) for name, value in parameters.items()]
    return ControllerNode(context=ros_context, parameter_overrides=overrides)


def _analysis(call) -> Float64MultiArray:
    """A captured control/analysis message (the node publishes it serialized)."""
    return deserialize_message(call[0][0], Float64MultiArray)


def drive(node: ControllerNode, x0: np.ndarray, seconds: float):
    """The node against the nominal model, step by step, as the plant's lockstep would."""
    wrenches, warnings, diagnostics, errors = Captured(), Captured(), Captured(), Captured()
    node.wrench_pub, node.diag_pub, node.analysis_pub = wrenches, diagnostics, errors
    node.get_logger = lambda: warnings
    model = ShipModel(load_vessel())
    x, states = np.array(x0, float), []
    for k in range(round(seconds * NS_PER_S) // DT_NS):
        node.on_odom(OdometrySample(k * DT_NS, x))
        tau = parse_wrench_stamped(wrenches.calls[-1][0][0]).values  # as the plant reads it
        states.append(x)
        x = rk4_step(model.state_derivative, x, tau, DT_NS / NS_PER_S)
    taus = np.array([parse_wrench_stamped(c[0][0]).values[:3] for c in wrenches.calls])
    return np.array(states), taus, warnings, diagnostics, errors


def test_near_conflicting_constraints_give_a_bounded_force_a_warning_and_no_divergence(ros_context):
    node = make_node(
        ros_context,
        {
            "constraints.names": ["roll", "path", "surge", "sway"],
            "constraints.surge.expression": "u - 1.0",
            "constraints.surge.beta": 1.0,
            "constraints.sway.expression": "v",
            "constraints.sway.beta": 1.0,
            "compensation.enabled": False,
        },
    )
    try:
        states, forces, warnings, diagnostics, errors = drive(
            node, make_state([3.095, 9.0, 0, 0, 0, 0], np.zeros(6)), 10.0
        )
    finally:
        node.destroy_node()
    assert np.all(np.isfinite(states)) and np.abs(forces).max() < 1e5
    eta = np.array([state_to_eta(x) for x in states])
    assert np.abs(eta[:, 2]).max() < 0.5 and np.abs(eta[:, 3:5]).max() < 1e-2
    texts = [args[0] for args, _ in warnings.calls]
    assert texts and all("near-conflicting constraints" in t for t in texts)
    assert all(kwargs.get("throttle_duration_sec") == 1.0 for _, kwargs in warnings.calls)
    status = [c[0][0].status[0] for c in diagnostics.calls]
    assert len(status) == 10  # at t = 0, 1, ..., 9 s: once per simulated second
    values = {kv.key: kv.value for kv in status[-1].values}
    assert status[-1].level == status[-1].WARN and status[-1].hardware_id == "ship_controller"
    assert float(values["conditioning_min"]) < 1e-2 and float(values["residual_max"]) > 0.1
    assert int(values["damped_steps"]) == 100
    labels = _analysis(errors.calls[-1]).layout.dim[0].label.split(",")
    assert labels[-2:] == ["conditioning", "residual"]
    data = _analysis(errors.calls[-1]).data
    assert data[-2] < 1e-2 and data[-1] > 0.1


def test_a_path_group_adds_path_heading_and_speed_and_names_them(ros_context):
    node = make_node(
        ros_context,
        {
            "constraints.names": ["roll"],
            "path.curve": "x**2 - y",
            "path.speed": 1.0,
            "path.direction": -1,
            "compensation.enabled": False,
        },
    )
    try:
        psi = float(np.arctan2(6.0, 1.0))
        x0 = make_state([3.0, 9.0, 0, 0, 0, psi], [1.0, 0, 0, 0, 0, 2 / 37**1.5])
        states, forces, warnings, diagnostics, errors = drive(node, x0, 2.0)
    finally:
        node.destroy_node()
    assert warnings.calls == []
    labels = _analysis(errors.calls[0]).layout.dim[0].label.split(",")
    assert labels == [
        "stamp_s",
        *(
            f"{part}_{c}"
            for part in ("constraint", "uncertainty")
            for c in ("fx", "fy", "fz", "mx", "my", "mz")
        ),
        *("roll", "roll_rate", "path", "path_rate", "heading", "heading_rate", "speed", "speed_rate"),
        *("conditioning", "residual"),
    ]
    values = {kv.key: kv.value for kv in diagnostics.calls[0][0][0].status[0].values}
    assert values["path.curve"] == "x**2 - y" and values["path.direction"] == "-1"
    assert values["constraints"] == "roll,path,heading,speed"
    assert np.hypot(*(states[-1, :2] - states[0, :2])) == pytest.approx(1.99, rel=1e-4)  # 199 steps at 1 m/s


@pytest.mark.parametrize(
    "parameters,message",
    [
        ({"constraints.names": ["roll", "path"], "path.curve": "x**2 - y"}, "rename constraints.path"),
        ({"constraints.names": ["roll"], "path.curve": "x**2 - z"}, "x and y only"),
        ({"constraints.names": ["roll"], "path.curve": "y", "path.direction": 0}, "direction"),
    ],
)
def test_a_bad_path_group_stops_the_node_naming_it(ros_context, parameters, message):
    with pytest.raises(ValueError, match=message):
        make_node(ros_context, parameters)
