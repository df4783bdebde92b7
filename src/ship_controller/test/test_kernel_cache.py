"""The controller's kernels are cached on disk: a second process loads them, sympy derives nothing."""

import os
import subprocess
import sys

from ship_controller.jit import CONTROLLER_KERNEL_SOURCES, HERE

PROBE = """
import time
start = time.perf_counter()
import numpy as np
from ship_controller import constraints
from ship_controller.constraints import CompiledConstraints, Constraint
from ship_controller.control_law import ConstrainedMotionController
from ship_controller.uncertainty_control import UncertaintyCompensator
from ship_plant.dynamics import ShipModel, make_state
from ship_plant.vessel import load_vessel

derived = []
original = constraints.derive_rows
constraints.derive_rows = lambda *a: derived.append(1) or original(*a)
nominal = ShipModel(load_vessel())
paper = [Constraint("roll", "phi", 4.0, 4.0), Constraint("path", "x**2 - y", 1.0, 2.0)]
compiled = CompiledConstraints(paper)
controller = ConstrainedMotionController(nominal, compiled, UncertaintyCompensator(nominal.M))
controller.step(make_state([3.0, 9.0, 0, 0, 0, 0], np.zeros(6)), 0.0)
k = compiled.kernels.batch_control_step
print(len(derived), sum(k.stats.cache_hits.values()), sum(k.stats.cache_misses.values()))
"""


def test_a_second_process_loads_the_generated_kernels_without_deriving(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba"), "SHIP_KERNEL_DIR": str(tmp_path / "gen")}

    def run():
        out = subprocess.run(
            [sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True
        )
        return tuple(int(n) for n in out.stdout.split())

    assert run() == (2, 0, 1)  # derived both constraints, compiled and written
    assert len(list((tmp_path / "gen").glob("ship_constraints_*.py"))) == 1
    assert run() == (0, 1, 0)  # neither derived nor compiled: loaded


def test_the_cache_key_covers_every_controller_kernel_source():
    sources = {p.name for p in HERE.glob("*.py")} - {
        "__init__.py",
        "actuation.py",  # numpy and the QP solver, no kernel
        "allocation.py",
        "closed_loop.py",
        "controller_node.py",
        "expressions.py",
        "path.py",
        # the baseline controllers: numpy, no kernel
        "backstepping.py",
        "baseline_controller_node.py",
        "baseline_laws.py",
        "dp_pid.py",
        "guidance.py",
        "pid_autopilot.py",
        "sliding_mode.py",
    }
    assert set(CONTROLLER_KERNEL_SOURCES) == sources


def test_the_oldest_generated_sets_are_pruned(tmp_path):
    from ship_controller.constraints import prune_generated

    (tmp_path / "__pycache__").mkdir()
    for k in range(5):
        source = tmp_path / f"ship_constraints_{k}.py"
        source.write_text("x = 1\n")
        (tmp_path / "__pycache__" / f"ship_constraints_{k}._evaluate-18.py311.nbi").write_text("")
        os.utime(source, (1e9 + k, 1e9 + k))  # written long ago, in order
    (tmp_path / "ship_constraints_new.py").write_text("x = 1\n")  # just written: stays
    assert prune_generated(tmp_path, keep=3) == 3
    assert sorted(p.name for p in tmp_path.glob("*.py")) == [
        "ship_constraints_3.py",
        "ship_constraints_4.py",
        "ship_constraints_new.py",
    ]
    assert sorted(p.name for p in (tmp_path / "__pycache__").iterdir()) == [
        "ship_constraints_3._evaluate-18.py311.nbi",
        "ship_constraints_4._evaluate-18.py311.nbi",
    ]
