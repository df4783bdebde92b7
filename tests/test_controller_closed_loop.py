"""The controller node against the real plant node in lockstep, against the in-process loop."""

from __future__ import annotations

import numpy as np
import pytest
from lockstep_client import LockstepClient, constant

from ship_controller.closed_loop import simulate
from ship_controller.constraints import CompiledConstraints, Constraint
from ship_controller.control_law import ConstrainedMotionController
from ship_controller.uncertainty_control import UncertaintyCompensator
from ship_plant.dynamics import ShipModel, make_state
from ship_plant.vessel import load_vessel

LOAD = [0.0, 3000.0, 0.0, 3000.0, 0.0, 5000.0]
POSE = [3.095, 9.0, 0.0, 0.0, 0.0, 0.0]
DT, DURATION = 0.01, 5.0


def in_process(compensate: bool):
    vessel = load_vessel()
    nominal = ShipModel(vessel)
    actual = ShipModel(vessel, mass_uncertainty=0.2, force_uncertainty=0.3)
    constraints = CompiledConstraints(
        [Constraint("roll", "phi", 4.0, 4.0), Constraint("path", "x**2 - y", 1.0, 2.0)]
    )
    compensator = UncertaintyCompensator(nominal.M) if compensate else None
    controller = ConstrainedMotionController(nominal, constraints, compensator)
    x0 = make_state(POSE, np.zeros(6))
    return simulate(actual, controller, x0, DT, DURATION, disturbance=lambda x, t: np.array(LOAD))


@pytest.mark.parametrize("compensate", [True, False])
def test_controller_node_reproduces_the_in_process_loop_bit_for_bit(ros_context, start_node, compensate):
    # The test plays the disturbance node: the same steady load, answered each step.
    client = LockstepClient(ros_context, control=None, disturbance=constant(LOAD))
    try:
        controller = start_node("controller", {"compensation": {"enabled": compensate}})
        plant = start_node(
            "plant",
            {
                "dt": DT,
                "duration": DURATION,
                "mass_uncertainty": 0.2,
                "force_uncertainty": 0.3,
                "initial_pose": POSE,
            },
        )
        assert client.spin_until(lambda: plant.poll() is not None, 60.0), plant.last_lines()
        assert plant.wait(5.0) == 0, plant.last_lines()
        client.spin_until_odometry(round(DURATION / DT) + 1)
        assert controller.poll() is None, controller.last_lines()
        over_dds = client.states()
    finally:
        client.close()
    reference = in_process(compensate)
    assert over_dds.shape == reference.states.shape
    assert np.array_equal(over_dds, reference.states), np.abs(over_dds - reference.states).max()
