"""The analysis takes the wrenches the plant applied, not the first a client sent for a step.

A stranger's controller sends each step a wrench stamped for the next step (5e7 N), then the
step's own (1e3 N).  The plant refuses the first by its stamp; in the bag both carry the
next step's stamp, the refused one first.  Read from the clients' messages alone, the
analysis took the refused ones (peak 9.9e7 N against 1.1e4 N, found from outside); the
plant's plant/accepted_wrenches say which it applied.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from early_wrench_controller import APPLIED_FORCE, EARLY_FORCE

from ship_analysis.analysis import read_bag
from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario

PROGRAM = Path(__file__).resolve().parent / "early_wrench_controller.py"


def test_the_wrenches_analysed_are_the_ones_the_plant_applied(tmp_path):
    result = run(
        load_scenario("paper_uncertain_compensated"),
        tmp_path / "run",
        duration=1.0,
        programs={"controller": [str(PROGRAM)]},
    )
    assert result.ok, result.failures
    data = read_bag(tmp_path / "run" / "bag")
    control = data.wrenches["control/wrench"]
    assert len(control.t) == 101  # every step answered, and the last odometry: 0 .. 1 s
    assert np.all(control.values[:, 0] == APPLIED_FORCE), np.unique(control.values[:, 0])
    assert np.abs(control.values).max() < EARLY_FORCE
    disturbance = data.wrenches["disturbance/wrench"]
    assert len(disturbance.t) == 101 and np.abs(disturbance.values).max() > 0
