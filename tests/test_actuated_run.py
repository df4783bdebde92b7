"""An actuated sailing run over DDS (every node a process, recorded), analysed from the bag alone.

river_bend_actuated_nominal: the river bend's curve, speed and constraints (roll, path,
heading, speed) through the catamaran's two propellers with rudders, bow thruster and two
fins, the controller solving the fundamental equation for actuator forces.
"""

from __future__ import annotations

import re

import pytest

from ship_analysis.actuator_analysis import actuator_file_of, bag_actuator_metrics
from ship_analysis.analysis import metrics, read_bag
from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario
from ship_plant.actuators import load_actuator_set

DURATION = 20.0  # s simulated
SCENARIO = "river_bend_actuated_nominal"


def controller_diagnostics_keys(bag) -> set[str]:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    keys: set[str] = set()
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        wanted = [c for c in reader.connections if c.topic == "/diagnostics"]
        for connection, _, raw in reader.messages(connections=wanted):
            for status in reader.deserialize(raw, connection.msgtype).status:
                if status.hardware_id == "ship_controller":
                    keys |= {kv.key for kv in status.values}
    return keys


@pytest.fixture(scope="module")
def sailed(tmp_path_factory):
    out = tmp_path_factory.mktemp("actuated")
    result = run(load_scenario(SCENARIO), out / SCENARIO, duration=DURATION)
    assert result.ok, result.failures
    bag = out / SCENARIO / "bag"
    data = read_bag(bag)
    return data, metrics(data), bag_actuator_metrics(bag), bag


def test_the_actuated_ship_follows_the_path(sailed):
    _, m, _, _ = sailed
    # Measured 5.7e-6 m (20 s; 7.8e-6 m over 60 s) and 2.3e-8 m for the ideal 6-DOF force
    # on the parabola (paper_path_sailing):
    # the actuators' lag and rate limits cost the path two orders of magnitude in the
    # transient, and a bound of 1e-4 m (18 times the measured) fails on any regression
    # that lets the allocation fall behind (a solve that leaves the reach, a wrong sign).
    assert m["cross_track_error"]["late_max_abs"] <= 1e-4
    assert m["heading_angle_error"]["late_max_abs"] <= 1e-4
    assert m["path"]["distance_sailed_m"] >= 0.9 * 1.5 * (DURATION - 5.0)


def test_no_actuator_exceeds_its_limits_and_every_step_is_accounted_for(sailed):
    data, _, a, _ = sailed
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


def test_the_controller_reports_saturation_and_the_residual_per_constraint(sailed):
    _, _, a, bag = sailed
    assert set(a["residual"]) == {"roll", "path", "heading", "speed"}
    assert actuator_file_of(bag) == str(load_actuator_set().source)  # /diagnostics names the set
    keys = controller_diagnostics_keys(bag)
    assert {f"actuation.residual_{row}_max" for row in a["residual"]} <= keys
    assert {f"actuation.saturated_steps.{name}" for name in load_actuator_set().force_names} <= keys
    # calm water, the nominal ship: every constraint row is met to a small residual
    for row, value in a["residual"].items():
        assert value["rms"] < 1e-2, row


def test_the_delivered_wrench_is_in_the_bag_beside_the_demand(sailed):
    data, m, _, _ = sailed
    assert "actuators/wrench" in data.wrenches and "control/wrench" in data.wrenches
    delivered, demanded = m["actuators/wrench_norm"], m["control/wrench_norm"]
    # calm water, the nominal ship: the actuators deliver what Q^c asks, to a few percent
    assert delivered["rms"] == pytest.approx(demanded["rms"], rel=0.05)


def test_a_strangers_vrx_style_controller_sails_the_actuated_plant_and_is_analysed(tmp_path):
    """--node controller=tests/vrx_style_driver.py: its Float64 commands drive the plant; the
    bag has what was delivered, and the analysis works without the project's control/actuation."""
    from pathlib import Path

    from ship_analysis.actuator_analysis import add_actuator_analysis
    from ship_analysis.analysis import write_metrics

    driver = str(Path(__file__).with_name("vrx_style_driver.py"))
    out = tmp_path / "stranger"
    result = run(load_scenario(SCENARIO), out, duration=3.0, programs={"controller": [driver]})
    assert result.ok, result.failures
    metrics_path = write_metrics(read_bag(out / "bag"), tmp_path / "analysis")
    figures = add_actuator_analysis(out / "bag", metrics_path, tmp_path / "analysis" / "figures")
    import json

    a = json.loads(metrics_path.read_text())["actuators"]
    assert a["steps"] == 300 and [f.name for f in figures] == ["actuators.png"]
    port = a["channels"]["port.thrust"]
    assert 0.0 < port["delivered_max"] <= 8000.0 and port["command_minus_delivered_rms"] is None
    assert a["residual"] == {}
    # the recorder awaited the driver's commands (its inputs), not the control/wrench it never
    # publishes: recording began well before the recorder's startup_timeout (30 s)
    log = (out / "logs" / "recorder.log").read_text()
    waited = [float(w) for w in re.findall(r"no publisher after ([0-9.]+) s", log)]
    assert waited and max(waited) < 15.0, log[-2000:]
