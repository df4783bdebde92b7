"""The disturbance node serving the plant's lockstep over DDS, against the ROS-free loads."""

from __future__ import annotations

import numpy as np
from lockstep_client import LockstepClient

from ship_disturbance.loads import EnvironmentConditions, EnvironmentLoads
from ship_graph.messages import stamp_to_ns, wrench_to_array
from ship_plant.vessel import load_vessel

ENVIRONMENT = {
    "seed": 11,
    "wind": {"speed": 10.0, "direction": 45.0, "gust_std": 1.0},
    "waves": {"mode": "jonswap", "height": 0.5, "period": 3.0, "direction": 90.0},
}


def test_disturbance_node_answers_each_step_with_the_loads_of_that_state(ros_context, start_node):
    client = LockstepClient(ros_context, control=None, disturbance=None)
    heard = client.listen("disturbance/wrench")
    try:
        start_node("disturbance", ENVIRONMENT)
        assert client.wait_for_talkers()
        plant = start_node(
            "plant",
            {"dt": 0.05, "duration": 3.0, "required_inputs": ["disturbance"], "observers": 1},
        )
        assert client.spin_until(lambda: plant.poll() is not None, 60.0), plant.last_lines()
        assert plant.wait(5.0) == 0, plant.last_lines()
        client.spin_for(0.3)
    finally:
        client.close()
    assert [stamp_to_ns(w.header.stamp) for w in heard] == client.stamps_ns()[: len(heard)]
    assert len(heard) == 61  # every odom, the last one (t = 3 s) too
    # the same loads in-process, from the same seed, on the states the plant published
    loads = EnvironmentLoads(
        load_vessel(),
        EnvironmentConditions(
            wind_speed=10.0,
            wind_direction=45.0,
            gust_std=1.0,
            wave_mode="jonswap",
            wave_height=0.5,
            wave_period=3.0,
            wave_direction=90.0,
            seed=11,
        ),
    )
    expected = [sum(loads.wrench(x, k * 0.05)) for k, x in enumerate(client.states()[: len(heard)])]
    np.testing.assert_allclose([wrench_to_array(w) for w in heard], expected, rtol=1e-12, atol=1e-9)
    assert np.abs(expected).max() > 1e3  # the loads are not trivially zero
