"""An actuated sailing run over DDS (every node a process, recorded), analysed from the bag alone.

river_bend_actuated_nominal: the river bend's curve, speed and constraints (roll, path,
heading, speed) through the catamaran's two propellers with rudders, bow thruster and two
fins, the controller solving the fundamental equation for actuator forces.
"""

from __future__ import annotations

import pytest

from ship_bringup.actuator_analysis import bag_actuator_metrics
from ship_bringup.analysis import metrics, read_bag
from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario
from ship_plant.actuators import load_actuator_set

DURATION = 20.0  # s simulated
SCENARIO = "river_bend_actuated_nominal"


@pytest.fixture(scope="module")
def sailed(tmp_path_factory):
    out = tmp_path_factory.mktemp("actuated")
    result = run(load_scenario(SCENARIO), out / SCENARIO, duration=DURATION)
    assert result.ok, result.failures
    bag = out / SCENARIO / "bag"
    data = read_bag(bag)
    return data, metrics(data), bag_actuator_metrics(bag)


def test_the_actuated_ship_follows_the_path(sailed):
    _, m, _ = sailed
    # Measured 5.7e-6 m (20 s) and 4.1e-8 m for the ideal 6-DOF force (paper_path_sailing):
    # the actuators' lag and rate limits cost the path two orders of magnitude in the
    # transient, and a bound of 1e-4 m (18 times the measured) fails on any regression
    # that lets the allocation fall behind (a solve that leaves the reach, a wrong sign).
    assert m["cross_track_error"]["late_max_abs"] <= 1e-4
    assert m["heading_angle_error"]["late_max_abs"] <= 1e-4
    assert m["path"]["distance_sailed_m"] >= 0.9 * 1.5 * (DURATION - 5.0)


def test_no_actuator_exceeds_its_limits_and_every_step_is_accounted_for(sailed):
    data, _, a = sailed
    steps = round(DURATION / 0.01)
    assert a is not None and a["steps"] == steps
    actuators = load_actuator_set()
    assert set(a["channels"]) == {c.name for c in actuators.channels}
    for name, channel in a["channels"].items():
        assert channel["beyond_bounds"] == 0.0, name
        assert (
            channel["minimum"] <= channel["delivered_min"] <= channel["delivered_max"] <= channel["maximum"]
        )
    # the propellers push (the hull's resistance at 1.5 m/s) and the rudders and fins move
    assert a["channels"]["port.thrust"]["impulse_Ns"] > 0.0
    assert a["channels"]["fin_port.angle"]["travel_rad"] > 0.0
    # every command topic is in the bag, one message per step (VRX: std_msgs/Float64)
    for c in actuators.channels:
        assert data.counts.get(f"/ship/{c.topic}", 0) >= steps, c.topic


def test_the_delivered_wrench_is_in_the_bag_beside_the_demand(sailed):
    data, m, _ = sailed
    assert "actuators/wrench" in data.wrenches and "control/wrench" in data.wrenches
    delivered, demanded = m["actuators/wrench_norm"], m["control/wrench_norm"]
    # calm water, the nominal ship: the actuators deliver what Q^c asks, to a few percent
    assert delivered["rms"] == pytest.approx(demanded["rms"], rel=0.05)
