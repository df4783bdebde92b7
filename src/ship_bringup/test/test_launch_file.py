"""launch/ship_sim.launch.py starts the graph `ship-sim run` starts: the same nodes, executables,
parameters and namespace, the plant's end the run's end.

ROS's `launch` and `launch_ros` are not on PyPI (ship-sim is this project's launch system
there), so where they are not installed the launch file is run against recording stand-ins
of the six classes it uses: each keeps what it was given, and LaunchConfiguration.perform
reads the context's launch_configurations as launch's does.  The values compared are the
runner's own: its node processes' command lines in a real run (test_runner covers their
DDS side); only what launch would do with the actions is not exercised here.
"""

from __future__ import annotations

import importlib.util
import sys
import types
from importlib import metadata
from pathlib import Path

import pytest

from ship_bringup.plan import graph_plan
from ship_bringup.processes import NodeProcess
from ship_bringup.scenario import load_scenario, packaged_scenarios

LAUNCH_FILE = Path(__file__).resolve().parents[1] / "launch" / "ship_sim.launch.py"


class _Recorded:
    def __init__(self, *args, **kwargs) -> None:
        self.args, self.kwargs = args, kwargs


class _LaunchConfiguration(_Recorded):
    def perform(self, context) -> str:
        return context.launch_configurations[self.args[0]]


def _stand_ins() -> dict[str, types.ModuleType]:
    names = {
        "launch": ["LaunchDescription"],
        "launch.actions": ["DeclareLaunchArgument", "EmitEvent", "OpaqueFunction", "RegisterEventHandler"],
        "launch.event_handlers": ["OnProcessExit"],
        "launch.events": ["Shutdown"],
        "launch.substitutions": [],
        "launch_ros.actions": ["Node"],
        "launch_ros": [],
    }
    modules = {}
    for module, classes in names.items():
        modules[module] = types.ModuleType(module)
        for cls in classes:
            setattr(modules[module], cls, type(cls, (_Recorded,), {}))
    modules["launch.substitutions"].LaunchConfiguration = _LaunchConfiguration
    return modules


@pytest.fixture()
def launch_description(monkeypatch):
    if importlib.util.find_spec("launch_ros") is None:
        for name, module in _stand_ins().items():
            monkeypatch.setitem(sys.modules, name, module)
    else:
        pytest.skip("launch_ros is installed: this test drives the stand-ins only")
    spec = importlib.util.spec_from_file_location("ship_sim_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description()


def _declared(actions) -> dict[str, str]:
    """{launch argument: its default}."""
    return {
        a.args[0]: a.kwargs["default_value"] for a in actions if type(a).__name__ == "DeclareLaunchArgument"
    }


def _launched(description, **arguments):
    """The actions the launch file's OpaqueFunction returns for these launch arguments."""
    (actions,) = description.args
    declared = {
        a.args[0]: a.kwargs["default_value"] for a in actions if type(a).__name__ == "DeclareLaunchArgument"
    }
    assert set(arguments) <= set(declared), f"undeclared launch arguments {set(arguments) - set(declared)}"
    (opaque,) = [a for a in actions if type(a).__name__ == "OpaqueFunction"]
    context = types.SimpleNamespace(launch_configurations={**declared, **arguments})
    return opaque.kwargs["function"](context)


def _nodes(actions) -> dict[str, dict]:
    return {a.kwargs["name"]: a.kwargs for a in actions if type(a).__name__ == "Node"}


def _console_scripts() -> dict[str, str]:
    return {ep.name: ep.value for ep in metadata.entry_points(group="console_scripts")}


def test_the_default_scenario_is_the_one_the_docker_image_runs(launch_description):
    (actions,) = launch_description.args
    defaults = {
        a.args[0]: a.kwargs["default_value"] for a in actions if type(a).__name__ == "DeclareLaunchArgument"
    }
    assert defaults["scenario"] in packaged_scenarios()
    assert defaults["scenario"] in (Path(__file__).parents[3] / "docker" / "Dockerfile").read_text()


@pytest.mark.parametrize("scenario", sorted(packaged_scenarios()))
def test_the_launch_file_starts_the_nodes_the_runner_starts(launch_description, scenario, tmp_path):
    launched = _nodes(_launched(launch_description, scenario=scenario, out_dir=str(tmp_path), duration="7.5"))
    plan = graph_plan(load_scenario(scenario), tmp_path, duration=7.5)
    assert list(launched) == [p.name for p in plan]
    scripts = _console_scripts()
    for planned in plan:
        node = launched[planned.name]
        # the executable is a console script of that package running the module the runner runs
        assert scripts[node["executable"]] == f"{planned.module}:main"
        assert node["package"] == planned.module.split(".")[0]
        assert node["namespace"] == "/ship"
        params_file, overrides = node["parameters"]
        assert Path(params_file) == load_scenario(scenario).path
        assert overrides == planned.overrides
    assert launched["plant"]["parameters"][1]["duration"] == 7.5
    if "recorder" in launched:
        assert launched["recorder"]["parameters"][1]["output_dir"] == str(tmp_path / "bag")


def test_the_plants_exit_shuts_the_launch_down(launch_description, tmp_path):
    actions = _launched(launch_description, scenario="paper_path_sailing_compensated", out_dir=str(tmp_path))
    plant = _nodes(actions)["plant"]
    handlers = [a.args[0] for a in actions if type(a).__name__ == "RegisterEventHandler"]
    assert len(handlers) == 1
    (handler,) = handlers
    assert handler.kwargs["target_action"].kwargs is plant
    (emit,) = handler.kwargs["on_exit"]
    assert type(emit.kwargs["event"]).__name__ == "Shutdown"


def test_the_runner_starts_each_node_with_the_plans_arguments(tmp_path, monkeypatch):
    # The other half of "in step": the runner's own command lines carry the plan.  NodeProcess.start
    # is what the runner calls for each node; its command is recorded before the real start.
    import ship_bringup.runner as runner

    started: dict[str, dict] = {}
    real_start = NodeProcess.start.__func__

    def start(cls, name, params_file, domain_id, log_dir, namespace="/ship", overrides=None, **kwargs):
        started[name] = {
            "params_file": params_file,
            "namespace": namespace,
            "overrides": dict(overrides or {}),
        }
        started[name]["module"] = kwargs.get("module")
        return real_start(cls, name, params_file, domain_id, log_dir, namespace, overrides, **kwargs)

    monkeypatch.setattr(NodeProcess, "start", classmethod(start))
    scenario = load_scenario("paper_path_sailing_compensated")
    result = runner.run(scenario, tmp_path / "run", duration=0.5)
    assert result.ok, result.failures
    plan = graph_plan(scenario, tmp_path / "run", duration=0.5)
    assert list(started) == [p.name for p in plan]
    for planned in plan:
        assert started[planned.name] == {
            "params_file": planned.params_file,
            "namespace": planned.namespace,
            "overrides": planned.overrides,
            "module": planned.module,
        }


def test_the_plant_settles_before_step_0_only_for_a_client_not_of_the_package(tmp_path, monkeypatch):
    # graph_settle: the packaged clients wait for their writer's match themselves (0 s in the plan);
    # a program of yours may not, and the plant waits its default 0.2 s for it
    import ship_bringup.runner as runner

    def plant_overrides(scenario) -> dict:
        return next(p for p in graph_plan(scenario, tmp_path / "plan") if p.name == "plant").overrides

    scenario = load_scenario("paper_uncertain_compensated")
    assert plant_overrides(scenario)["graph_settle"] == 0.0
    scenario.parameters["plant"]["graph_settle"] = 0.5  # the scenario's own value is kept
    assert "graph_settle" not in plant_overrides(scenario)
    del scenario.parameters["plant"]["graph_settle"]

    started: dict[str, dict] = {}
    real_start = NodeProcess.start.__func__

    def start(cls, name, params_file, domain_id, log_dir, namespace="/ship", overrides=None, **kwargs):
        started[name] = dict(overrides or {})
        return real_start(cls, name, params_file, domain_id, log_dir, namespace, overrides, **kwargs)

    monkeypatch.setattr(NodeProcess, "start", classmethod(start))
    example = Path(__file__).resolve().parents[3] / "examples" / "byo_controller.py"
    result = runner.run(scenario, tmp_path / "run", duration=0.2, programs={"controller": [str(example)]})
    assert result.ok, result.failures
    assert "graph_settle" not in started["plant"]
