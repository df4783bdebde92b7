"""Multi-rate over real DDS: the plant awaits the control every control_period and holds it between.

A client answers every odometry (control and disturbance): its control wrench is applied only
at the control instants (the others are refused, counted as 'instant'), and the plant's
states are those of integrating with each control instant's wrench held, bit for bit.
"""

from __future__ import annotations

import numpy as np
from lockstep_client import LockstepClient

from ship_graph.messages import make_wrench, stamp_to_ns
from ship_plant.dynamics import ShipModel
from ship_plant.integration import rk4_step
from ship_plant.vessel import load_vessel

DT, EVERY = 0.01, 5


def varying(odom):
    k = round(stamp_to_ns(odom.header.stamp) / (DT * 1e9))
    return [make_wrench(np.array([2000.0 + 100.0 * k, 50.0 * k, 0.0, 0.0, 0.0, 30.0 * k]), odom.header.stamp)]


def test_the_plant_holds_the_control_between_control_instants(ros_context, start_node):
    client = LockstepClient(
        ros_context, control=varying, disturbance=lambda o: [make_wrench(np.zeros(6), o.header.stamp)]
    )
    try:
        plant = start_node(
            "plant",
            {
                "dt": DT,
                "duration": 1.0,
                "control_period": DT * EVERY,
                "initial_velocity": [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            },
        )
        assert client.spin_until(lambda: plant.poll() is not None, 60.0), plant.last_lines()
        assert plant.wait(5.0) == 0, plant.last_lines()
        client.spin_for(0.3)
    finally:
        client.close()
    states = client.states()
    assert len(states) == 101
    diagnostics = client.last_diagnostics()
    assert diagnostics["control_accepted"] == str(100 // EVERY)  # t = 0, 0.05, ..., 0.95
    # every control between instants is refused: as not a control instant when it comes in its
    # own step; by its stamp when, under load, it comes after the step had its disturbance and
    # the plant went on to a control instant; the last one may come after the run's end
    refused = int(diagnostics.get("control_rejected_instant", 0)) + int(
        diagnostics.get("control_rejected_stamp", 0)
    )
    assert 100 - 100 // EVERY - 1 <= refused <= 100 - 100 // EVERY, diagnostics
    assert diagnostics["control_rejected"] == str(refused), diagnostics
    assert diagnostics["control_missing"] == "0"
    model = ShipModel(load_vessel())
    x = states[0]
    for k in range(100):
        held = k - k % EVERY
        tau = varying_wrench(held)
        x = rk4_step(model.state_derivative, x, tau, DT, 1)
        assert np.array_equal(x, states[k + 1]), k


def varying_wrench(k: int) -> np.ndarray:
    return np.array([2000.0 + 100.0 * k, 50.0 * k, 0.0, 0.0, 0.0, 30.0 * k])


def test_the_compensated_run_on_the_estimate_at_20_hz(tmp_path):
    """paper_path_sailing_compensated_rtk: the controller answers odometry/filtered every 0.05 s."""
    from rosbags.highlevel import AnyReader

    from ship_bringup.runner import run
    from ship_bringup.scenario import load_scenario

    result = run(load_scenario("paper_path_sailing_compensated_rtk"), tmp_path / "run", duration=2.0)
    assert result.ok, result.failures
    stamps: dict[str, list[int]] = {}
    with AnyReader([tmp_path / "run" / "bag"]) as reader:
        for connection, _, raw in reader.messages():
            if connection.topic in ("/ship/control/wrench", "/ship/odometry/filtered", "/ship/odom"):
                msg = reader.deserialize(raw, connection.msgtype)
                stamps.setdefault(connection.topic, []).append(stamp_to_ns(msg.header.stamp))
    every = [round(k * 0.05 * 1e9) for k in range(41)]  # 0 .. 2 s
    assert stamps["/ship/odometry/filtered"] == every
    assert stamps["/ship/control/wrench"] == every
    assert len(stamps["/ship/odom"]) == 201


def test_a_baseline_controller_on_the_estimate(tmp_path):
    """river_bend_los_pid with sensors and the estimator: the baseline node answers odometry/filtered."""
    import yaml
    from rosbags.highlevel import AnyReader

    from ship_bringup.runner import run
    from ship_bringup.scenario import load_scenario, packaged_scenarios

    data = yaml.safe_load(packaged_scenarios()["river_bend_los_pid"].read_text())
    plant = data["/**/plant"]["ros__parameters"]
    data["/**/controller"]["ros__parameters"] |= {"state_topic": "odometry/filtered", "control_period": 0.05}
    data["/**/sensors"] = {"ros__parameters": {"gnss": {"preset": "rtk", "rate": 10.0, "latency": 5}}}
    data["/**/estimator"] = {
        "ros__parameters": {
            "initial_pose": list(plant["initial_pose"]),  # copies: rcl refuses YAML aliases
            "initial_velocity": list(plant["initial_velocity"]),
        }
    }
    path = tmp_path / "los_on_estimate.yaml"
    path.write_text(yaml.safe_dump(data))
    result = run(load_scenario(str(path)), tmp_path / "run", duration=1.0)
    assert result.ok, result.failures
    with AnyReader([tmp_path / "run" / "bag"]) as reader:
        wrenches = [
            stamp_to_ns(reader.deserialize(raw, c.msgtype).header.stamp)
            for c, _, raw in reader.messages()
            if c.topic == "/ship/control/wrench"
        ]
    assert wrenches == [round(k * 0.05 * 1e9) for k in range(21)]
