"""What a run starts: each node of a scenario with its package, executable and parameters.

One plan for both ways a graph comes up: the runner (`ship-sim run`, processes or a fork
server) and the launch file (`launch/ship_sim.launch.py`, for a full ROS install with
`ros2 launch`).  Keeping it here is what keeps the two in step (test_launch_file).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

from .processes import node_module
from .scenario import Scenario

# The order the runner starts the nodes in: the plant last, once everything it waits for is up.
START_ORDER = ("recorder", "disturbance", "sensors", "estimator", "controller", "plant")
NAMESPACE = "/ship"


def default_out_dir(scenario: Scenario) -> Path:
    """runs/<scenario>-<time> under the working directory: a new folder for each run."""
    return Path("runs") / f"{scenario.name}-{datetime.now():%Y%m%d-%H%M%S}"


@dataclass(frozen=True)
class PlannedNode:
    """One node of the graph as `ros2 run PACKAGE EXECUTABLE --ros-args ...` would start it."""

    name: str  # the scenario's section, and the node's name
    module: str  # the Python module the runner starts (`python -m MODULE`)
    params_file: Path  # the scenario file
    overrides: dict[str, object] = field(default_factory=dict)  # -p NAME:=VALUE after the file
    namespace: str = NAMESPACE

    @property
    def package(self) -> str:
        return self.module.split(".")[0]

    @property
    def executable(self) -> str:
        """The console script of the package that runs the module (its setup.py entry point)."""
        return self.module.rsplit(".", 1)[1]


def node_overrides(
    scenario: Scenario, out_dir: Path, duration: float | None = None, realtime: bool = False
) -> dict[str, dict[str, object]]:
    """The parameters a run sets on top of the scenario file, per node: where the bag goes,
    what the recorder draws and waits for, the run's duration and clock."""
    overrides: dict[str, dict[str, object]] = {name: {} for name in scenario.nodes}
    if duration is not None:
        overrides["plant"]["duration"] = float(duration)
    if realtime:
        overrides["plant"]["time_mode"] = "realtime"
    if "recorder" in scenario.nodes:
        recorder = overrides["recorder"]
        recorder["output_dir"] = str(out_dir / "bag")
        clients = [n for n in scenario.nodes if n in ("controller", "disturbance", "sensors", "estimator")]
        if clients:
            recorder["clients"] = clients
        # the recorder draws the path and the hull the controller and the plant use (ship_recorder.frames)
        controller = scenario.parameters.get("controller", {})
        path = controller.get("constraints", {}).get("path", {})
        curve = controller.get("path", {}).get("curve") if isinstance(controller.get("path"), dict) else None
        if curve:  # a path group (path.curve): the curve it sails
            recorder["path_expression"] = str(curve)
        elif isinstance(path, dict) and path.get("expression"):
            recorder["path_expression"] = str(path["expression"])
        plant = scenario.parameters.get("plant", {})
        if plant.get("vessel_file"):
            recorder["vessel_file"] = str(plant["vessel_file"])
        if plant.get("control_input") == "actuators":
            recorder["record_actuators"] = True
            if plant.get("actuator_file"):
                recorder["actuator_file"] = str(plant["actuator_file"])
    # The plant waits for the recorder (it hears odom, answers nothing) as for its clients.
    overrides["plant"]["observers"] = int("recorder" in scenario.nodes)
    # Every client is a packaged node, which waits for its wrench writer's match itself: the
    # plant's settle before step 0 (graph_settle, for any other client: docs/graph.md) would
    # be 0.2 s of nothing.  The runner keeps it for a program of yours (--node) or a --remote role,
    # and it stays for the sensing chain: a sensed run over DDS once differed from the in-process
    # engine's state for state without it (1 CI run in 4, passed when run again; not understood).
    if "graph_settle" not in scenario.parameters.get("plant", {}) and "sensors" not in scenario.nodes:
        overrides["plant"]["graph_settle"] = 0.0
    _chain_overrides(scenario, overrides)
    return overrides


def _chain_overrides(scenario: Scenario, overrides: dict[str, dict[str, object]]) -> None:
    """Multi-rate and sensing: the controller's control_period is the plant's (it holds the command
    between) and the estimator's publish_period.  The sensors hear odom as the recorder does (an
    observer the plant waits for); each node of the chain sensors -> estimator -> controller waits
    for the next one's reader before its first answer."""
    controller = scenario.parameters.get("controller", {})
    period = controller.get("control_period")
    if period:
        overrides["plant"].setdefault("control_period", float(period))
        if "estimator" in scenario.nodes:
            overrides["estimator"].setdefault("publish_period", float(period))
    if "sensors" not in scenario.nodes:
        return
    dt = float(scenario.parameters["plant"].get("dt", 0.01))
    overrides["plant"]["observers"] += 1
    overrides["sensors"]["dt"] = dt
    if "estimator" in scenario.nodes:
        overrides["sensors"]["min_subscribers"] = 1
        overrides["estimator"]["dt"] = dt
        if controller.get("state_topic") == "odometry/filtered":
            overrides["estimator"]["min_subscribers"] = 1


def graph_plan(
    scenario: Scenario, out_dir: Path, duration: float | None = None, realtime: bool = False
) -> list[PlannedNode]:
    """Every node of the scenario, in the order the runner starts them."""
    overrides = node_overrides(scenario, out_dir, duration, realtime)
    return [
        PlannedNode(
            name=name,
            module=node_module(name, scenario.parameters[name]),
            params_file=scenario.path,
            overrides=overrides[name],
        )
        for name in sorted(scenario.nodes, key=START_ORDER.index)
    ]
