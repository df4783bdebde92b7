"""Each node's start, alone in a fresh process: import, then build the node (no DDS peers).

    python bench/bench_startup.py            # medians of 3 per node: CPU s, wall s, heavy modules
    python bench/bench_startup.py --child MODULE CLASS   # one start (what the parent runs)

CPU time is what matters on a loaded machine: the four node processes of a run start at
once, on two cores here, so the first /clock waits for about their summed CPU over the
cores (docs/performance.md, "The graph's speed").  "heavy" lists the large libraries the start pulled in
(sympy, scipy.optimize, matplotlib, ...): a node should import none it does not use.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

NODES = {
    "plant": ("ship_plant.plant_node", "PlantNode"),
    "controller": ("ship_controller.controller_node", "ControllerNode"),
    "disturbance": ("ship_disturbance.disturbance_node", "DisturbanceNode"),
    "recorder": ("ship_recorder.recorder_node", "RecorderNode"),
}
HEAVY = ("sympy", "scipy.optimize", "scipy.stats", "matplotlib", "pandas", "dask", "pyarrow", "contourpy")
SCENARIO = "paper_uncertain_compensated"


def child(module: str, cls: str, bag: str) -> None:
    wall0, cpu0 = time.perf_counter(), time.process_time()
    import importlib

    import rclpy

    node_class = getattr(importlib.import_module(module), cls)
    from ship_bringup.scenario import load_scenario

    args = ["--ros-args", "--params-file", str(load_scenario(SCENARIO).path), "-r", "__ns:=/ship"]
    args += ["--log-level", "fatal"]
    if cls == "RecorderNode":
        args += ["-p", f"output_dir:={bag}", "-p", "path_expression:=x**2 - y"]
        args += ["-p", "clients:=[controller,disturbance]"]
    rclpy.init(args=args)
    node_class()
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    heavy = [m for m in HEAVY if m in sys.modules]
    print(f"{cpu:.3f} {wall:.3f} {','.join(heavy) or '-'}", flush=True)
    os._exit(0)  # the start is measured, not the teardown


def measure(repeats: int = 3) -> dict[str, tuple[float, float, str]]:
    """node -> (median CPU s, median wall s, heavy modules) of `repeats` starts, nodes interleaved."""
    runs: dict[str, list[list[str]]] = {name: [] for name in NODES}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            for name, (module, cls) in NODES.items():
                bag = str(Path(tmp) / f"bag_{name}_{k}")
                out = subprocess.run(
                    [sys.executable, __file__, "--child", module, cls, bag],
                    capture_output=True,
                    text=True,
                    timeout=300,
                    env={**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
                )
                if out.returncode != 0 or not out.stdout.split():
                    raise RuntimeError(f"{name}: {out.stderr[-2000:]}")
                runs[name].append(out.stdout.split())
    return {
        name: (
            statistics.median(float(r[0]) for r in rows),
            statistics.median(float(r[1]) for r in rows),
            rows[-1][2],
        )
        for name, rows in runs.items()
    }


def report_rows(repeats: int = 3) -> list[tuple[str, str]]:
    figures = measure(repeats)
    rows = [
        (f"start of the {name} node alone (import, build)", f"{cpu:.2f} s CPU, {wall:.2f} s wall; heavy: {h}")
        for name, (cpu, wall, h) in figures.items()
    ]
    total = sum(cpu for cpu, _, _ in figures.values())
    per_core = total / (os.cpu_count() or 1)
    rows.append(("the four starts together", f"{total:.2f} s CPU ({per_core:.2f} s per core)"))
    return rows


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        child(*sys.argv[2:5])
    else:
        for name, value in report_rows():
            print(f"{name}: {value}")
