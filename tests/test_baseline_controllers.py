"""The baseline controller node against the real plant node in lockstep, against the in-process loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from lockstep_client import LockstepClient

from ship_controller.baseline_laws import build_law
from ship_controller.closed_loop import simulate_law
from ship_controller.path import PathSpec
from ship_plant.dynamics import ShipModel, make_state
from ship_plant.vessel import load_vessel

MODULE = "ship_controller.baseline_controller_node"
DT, DURATION = 0.01, 3.0
CIRCLE = {"curve": "x**2 + y**2 - 900.0", "speed": 1.0, "direction": 1}
# started 0.3 m outside the circle and 0.05 rad heeled, so every loop has work to do
POSE = [30.3, 0.0, 0.0, 0.05, 0.0, -math.pi / 2]
VELOCITY = [1.0, 0.0, 0.0, 0.0, 0.0, -1.0 / 30.0]
CASES = {
    "los_pid": ({"law": "los_pid"}, CIRCLE),
    "los_ismc": ({"law": "los_ismc"}, CIRCLE),
    "backstepping": ({"law": "backstepping"}, CIRCLE),
    "dp_pid": ({"law": "dp_pid", "dp": {"setpoint": [32.0, -1.0, -1.4]}}, None),
}


def in_process(law: str):
    baseline, path = CASES[law]
    vessel = load_vessel()
    spec = PathSpec(path["curve"], path["speed"], path["direction"]) if path else None
    setpoint = baseline.get("dp", {}).get("setpoint", (0.0, 0.0, 0.0))
    controller = build_law(law, vessel, spec, setpoint=setpoint)
    return simulate_law(ShipModel(vessel), controller.step, make_state(POSE, VELOCITY), DT, DURATION)


@pytest.mark.parametrize("law", list(CASES))
def test_baseline_node_reproduces_the_in_process_loop_bit_for_bit(ros_context, start_node, law):
    baseline, path = CASES[law]
    client = LockstepClient(ros_context, control=None, disturbance=None)
    try:
        params = {"baseline": baseline} | ({"path": path} if path else {})
        controller = start_node("controller", params, module=MODULE)
        plant = start_node(
            "plant",
            {
                "dt": DT,
                "duration": DURATION,
                "required_inputs": ["control"],
                "observers": 1,
                "initial_pose": POSE,
                "initial_velocity": VELOCITY,
            },
        )
        assert client.spin_until(lambda: plant.poll() is not None, 60.0), plant.last_lines()
        assert plant.wait(5.0) == 0, plant.last_lines()
        client.spin_until_odometry(round(DURATION / DT) + 1)
        assert controller.poll() is None, controller.last_lines()
        over_dds = client.states()
    finally:
        client.close()
    reference = in_process(law)
    assert over_dds.shape == reference.states.shape
    assert np.array_equal(over_dds, reference.states), np.abs(over_dds - reference.states).max()
    assert np.abs(reference.wrench).max() > 0  # it did steer


def test_baseline_node_through_real_actuators_answers_every_step(ros_context, start_node):
    """actuation.mode generalised: the law's wrench allocated to the catamaran's propellers, rudders,
    tunnel thruster and fins (the plant's control_input actuators); the plant steps on the commands
    for the whole run, and the backstepping stand-in still holds the circle."""
    from ship_controller.guidance import Curve

    client = LockstepClient(ros_context, control=None, disturbance=None)
    try:
        controller = start_node(
            "controller",
            {"baseline": {"law": "backstepping"}, "path": CIRCLE, "actuation": {"mode": "generalised"}},
            module=MODULE,
        )
        plant = start_node(
            "plant",
            {
                "control_input": "actuators",
                "dt": DT,
                "duration": DURATION,
                "required_inputs": ["control"],
                "observers": 1,
                "initial_pose": POSE,
                "initial_velocity": VELOCITY,
            },
        )
        assert client.spin_until(lambda: plant.poll() is not None, 120.0), plant.last_lines()
        assert plant.wait(5.0) == 0, plant.last_lines()
        client.spin_until_odometry(round(DURATION / DT) + 1)
        assert controller.poll() is None, controller.last_lines()
        states = client.states()
    finally:
        client.close()
    assert states.shape == (round(DURATION / DT) + 1, 13) and np.all(np.isfinite(states))
    cross = Curve(CIRCLE["curve"], 1).nearest(states[:, 0], states[:, 1]).cross_track
    assert abs(cross[0]) == pytest.approx(0.3, abs=1e-9)
    # slower than the ideal wrench (the actuators' lags and rates), but on its way back to the circle
    assert abs(cross[-1]) < 0.3 and abs(cross[-1]) < abs(cross[-50]) < np.abs(cross).max()
