"""Every node program started with --help prints its parameters and exits 0, without joining a graph."""

from __future__ import annotations

import subprocess
import sys

import pytest

NODES = {
    "ship_plant.plant_node": ("plant", ["dt", "duration", "mass_uncertainty", "initial_pose"]),
    "ship_controller.controller_node": ("controller", ["compensation.enabled", "path.curve"]),
    "ship_disturbance.disturbance_node": ("disturbance", ["wind.speed", "seed"]),
    "ship_recorder.recorder_node": ("recorder", ["output_dir", "chunk_bytes"]),
    "ship_sensors.sensor_node": ("sensors", ["gnss.preset", "imu.gyro_sigma", "compass.latency", "seed"]),
    "ship_sensors.estimator_node": ("estimator", ["gnss.preset", "publish_period", "initial_sigma.position"]),
}


@pytest.mark.parametrize("module", sorted(NODES))
def test_help_lists_the_parameters_and_exits(module, tmp_path):
    name, expected = NODES[module]
    result = subprocess.run(
        [sys.executable, "-m", module, "--help"], capture_output=True, text=True, timeout=60, cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr[-2000:]
    lines = result.stdout.splitlines()
    assert lines[0].startswith(f"{name}: its ROS parameters")
    listed = {line.split()[0] for line in lines[1:] if line.startswith("  ") and not line.startswith("   ")}
    assert set(expected) <= listed, sorted(listed)
    if module == "ship_recorder.recorder_node":  # an integer range printed as integers
        assert "chunk_bytes (integer, default 1048576; range [4096, " in result.stdout
    assert list(tmp_path.iterdir()) == []  # nothing written where it was started (the recorder's bag)
