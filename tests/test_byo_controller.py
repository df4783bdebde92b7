"""The bring-your-own-controller example drives the plant in lockstep in place of the project's controller."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ship_analysis.analysis import read_bag
from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "byo_controller.py"


def test_example_controller_replaces_the_controller_and_keeps_station(tmp_path):
    result = run(
        load_scenario("paper_uncertain_compensated"),
        tmp_path / "run",
        duration=10.0,
        programs={"controller": [str(EXAMPLE)]},
    )
    assert result.ok, result.failures
    data = read_bag(tmp_path / "run" / "bag")
    assert len(data.odom.t) == 1001  # every step answered: 0 .. 10 s at dt = 0.01 s
    wrench = data.wrenches["control/wrench"]
    assert np.array_equal(wrench.t, data.odom.t[:-1]) or np.array_equal(wrench.t, data.odom.t)
    drift = np.hypot(data.odom.values[:, 0] - 3.095, data.odom.values[:, 1] - 9.0)
    # PD station keeping against wind, waves and a 0.3 m/s current: metres, not tens of metres
    assert drift.max() < 2.0, drift.max()
    assert np.abs(wrench.values).max() > 100.0  # it did push
