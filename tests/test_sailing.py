"""The three sailing scenarios over DDS (every node a process, recorded), analysed from the bag alone."""

from __future__ import annotations

import numpy as np
import pytest

from ship_analysis.analysis import metrics, read_bag
from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario

DURATION = 30.0  # s simulated
TRANSIENT = 5.0  # s: the distance is asked from the rest of the run
NOMINAL = "paper_path_sailing"
COMPENSATED = ("paper_path_sailing_compensated", "river_bend")
LABELS = [
    *("roll", "roll_rate", "path", "path_rate", "heading", "heading_rate", "speed", "speed_rate"),
    *("conditioning", "residual"),
]


@pytest.fixture(scope="module")
def sailed(tmp_path_factory):
    out = tmp_path_factory.mktemp("sailing")
    runs = {}
    for name in (NOMINAL, *COMPENSATED):
        scenario = load_scenario(name)
        result = run(scenario, out / name, duration=DURATION)
        assert result.ok, result.failures
        data = read_bag(out / name / "bag")
        runs[name] = (scenario.parameters["controller"]["path"], data, metrics(data))
    return runs


@pytest.mark.parametrize("name", [NOMINAL, *COMPENSATED])
def test_the_bag_alone_names_the_curve_and_each_constraint(sailed, name):
    path, data, m = sailed[name]
    assert data.path == {
        "curve": path["curve"],
        "speed": path["speed"],
        "direction": path["direction"],
        "speed_constraint": path["speed_constraint"],
    }
    assert data.constraint_labels == LABELS
    assert data.counts.get("/ship/visualization/path") == 1  # the runner passed path.curve to the recorder
    assert m["constraint_conditioning"]["worst"] > 0.5  # roll, path, heading, speed: well-conditioned
    assert m["constraint_residual"]["worst"] < 1e-9  # the fundamental equation met them exactly


@pytest.mark.parametrize("name", [NOMINAL, *COMPENSATED])
def test_the_ship_travels_along_the_path(sailed, name):
    path, _, m = sailed[name]
    assert m["path"]["distance_sailed_m"] >= 0.9 * path["speed"] * (DURATION - TRANSIENT)
    assert m["path"]["along_path_speed_late_mean_m_s"] == pytest.approx(path["speed"], rel=1e-3)


def test_nominal_sailing_meets_the_bounds(sailed):
    _, data, m = sailed[NOMINAL]
    assert m["cross_track_error"]["late_max_abs"] <= 1e-5
    assert m["heading_angle_error"]["late_max_abs"] <= 1e-4
    assert m["path"]["roll_late_max_abs_rad"] <= 1e-6
    assert m["roll_error"]["late_max_abs"] <= 1e-6
    # Started on the tangent at speed (x = 3, u = U = 1 m/s, v = 0, r = U kappa = 8.886e-3 rad/s),
    # every constraint error is zero at step 0 and Q^c is what the nominal hull needs to follow
    # the curve (catamaran.yaml damping, added_mass; m = 33 t, z_g = -0.29 m):
    #   surge  X = d1 u + q1 u^2 = 42.33 + 158.24                           =   201 N (its resistance)
    #   sway   Y = (m + A11) u r = 36300 * 8.886e-3                         =   323 N
    #   roll   K = m |z_g| u r                                              =    85 N m
    #   yaw    N = N_r r + N_rr r^2 + M66 r_dot = 2496 + 345 - 3993          = -1152 N m,
    # M66 = I_z + A66 = 2.809e6 kg m^2 and r_dot = U^2 dkappa/ds = -24 x U^2 / (1 + 4x^2)^3
    # = -1.421e-3 rad/s^2 (the turn slows: kappa falls along y = x^2).  |Q^c| = 1216 at t = 0,
    # its peak.  +-40 % of it: passes a few tens of % change of N_r or A66 (which move N by
    # their share), fails the old hull's 3.0e3 (2952 N of surge resistance), a Q^c with the yaw
    # damping but not the turn's slowing (2.87e3) or the reverse (4.01e3), and the 9.2e5 of a
    # start 80 deg off the tangent.
    assert 0.6 * 1216 < m["path"]["constraint_wrench_peak"] < 1.4 * 1216
    assert m["control/uncertainty_wrench_norm"]["peak"] == 0.0


@pytest.mark.parametrize("name", COMPENSATED)
def test_compensated_sailing_stays_on_the_path_in_the_river(sailed, name):
    _, data, m = sailed[name]
    assert m["cross_track_error"]["late_max_abs"] <= 1e-3
    assert m["heading_angle_error"]["late_max_abs"] <= 1e-3
    assert m["control/uncertainty_wrench_norm"]["rms"] > 0.0  # Q^u carries what the controller does not know
    assert np.isfinite(m["path"]["constraint_wrench_peak"]) and m["path"]["constraint_wrench_peak"] < 5e4


def test_a_path_group_over_dds_reproduces_the_in_process_loop_bit_for_bit(ros_context, start_node):
    from lockstep_client import LockstepClient

    from ship_controller.closed_loop import simulate
    from ship_controller.constraints import CompiledConstraints, Constraint
    from ship_controller.control_law import ConstrainedMotionController
    from ship_controller.path import PathSpec, path_constraints
    from ship_plant.dynamics import ShipModel, make_state
    from ship_plant.vessel import load_vessel

    pose = [3.0, 9.0, 0.0, 0.0, 0.0, float(np.arctan2(6.0, 1.0))]
    velocity = [1.0, 0.0, 0.0, 0.0, 0.0, 2 / 37**1.5]
    client = LockstepClient(ros_context, control=None, disturbance=None)
    try:
        controller = start_node(
            "controller",
            {
                "constraints": {"names": ["roll"]},
                "path": {"curve": "x**2 - y", "speed": 1.0, "direction": -1},
                "compensation": {"enabled": False},
            },
        )
        plant = start_node(
            "plant",
            {
                "dt": 0.01,
                "duration": 5.0,
                "required_inputs": ["control"],
                "observers": 1,  # the test's client: it hears odometry from step 0
                "initial_pose": pose,
                "initial_velocity": velocity,
            },
        )
        assert client.spin_until(lambda: plant.poll() is not None, 60.0), plant.last_lines()
        assert plant.wait(5.0) == 0, plant.last_lines()
        client.spin_until_odometry(501)
        assert controller.poll() is None, controller.last_lines()
        over_dds = client.states()
    finally:
        client.close()
    nominal = ShipModel(load_vessel())
    constraints = CompiledConstraints(
        [Constraint("roll", "phi", 4.0, 4.0), *path_constraints(PathSpec("x**2 - y", 1.0, -1))]
    )
    reference = simulate(
        nominal, ConstrainedMotionController(nominal, constraints), make_state(pose, velocity), 0.01, 5.0
    )
    assert over_dds.shape == reference.states.shape
    assert np.array_equal(over_dds, reference.states), np.abs(over_dds - reference.states).max()
