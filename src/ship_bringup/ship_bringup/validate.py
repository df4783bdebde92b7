"""Check a scenario before any node process starts: every section against its node's declarations.

Each node class is built in-process, in a private rclpy context with the scenario file as
its parameter file, exactly as the node process would be: a value out of range or of the
wrong type, a bad vessel file or constraint expression raises there, with the parameter
named.  A parameter the node does not declare is an error too (rclpy would ignore it).
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import json
import math
import os
import tempfile
from pathlib import Path

from .processes import BASELINE_CONTROLLER_MODULE, node_module, ros_arg
from .scenario import Scenario, ScenarioError

NODE_CLASSES = {
    "plant": "PlantNode",
    "controller": "ControllerNode",
    "disturbance": "DisturbanceNode",
    "recorder": "RecorderNode",
    "sensors": "SensorNode",
    "estimator": "EstimatorNode",
}
CLASSES_BY_MODULE = {BASELINE_CONTROLLER_MODULE: "BaselineControllerNode"}


def flatten(parameters: dict, prefix: str = "") -> dict[str, object]:
    """{'a': {'b': 1}} -> {'a.b': 1}, as ROS names nested parameters."""
    out: dict[str, object] = {}
    for key, value in parameters.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out |= flatten(value, f"{name}.")
        else:
            out[name] = value
    return out


def non_finite(parameters: dict) -> list[str]:
    """The (flattened) names of parameters holding a NaN or an infinity, alone or in a list."""

    def bad(value) -> bool:
        if isinstance(value, float):
            return not math.isfinite(value)
        return isinstance(value, list) and any(bad(v) for v in value)

    return [name for name, value in flatten(parameters).items() if bad(value)]


def node_arguments(scenario_path: Path, overrides: dict[str, object], namespace: str = "/ship") -> list[str]:
    """The --ros-args of one node of a run: namespace, the scenario file, the run's overrides."""
    args = ["--ros-args", "-r", f"__ns:={namespace}", "--params-file", str(scenario_path)]
    for key, value in overrides.items():
        args += ["-p", f"{key}:={ros_arg(value)}"]
    return args


def build_node(scenario: Scenario, node_name: str, context, **node_options):
    """Build the node class of node_name on context; raise ScenarioError naming file, node, parameter.

    Its parameters come from context's arguments or node_options' cli_args (node_arguments).
    A parameter the scenario gives that the node does not declare is an error too.
    """
    where = f"scenario {scenario.path}: node '{node_name}'"
    node = None
    try:
        name = node_module(node_name, scenario.parameters[node_name])
        module = importlib.import_module(name)
        node = getattr(module, CLASSES_BY_MODULE.get(name, NODE_CLASSES[node_name]))(
            context=context, **node_options
        )
        unknown = sorted(n for n in flatten(scenario.parameters[node_name]) if not node.has_parameter(n))
        if unknown:
            raise ScenarioError(f"{where}: unknown parameter(s) {', '.join(unknown)}")
    except ScenarioError:
        if node is not None:
            node.destroy_node()
        raise
    except Exception as exc:
        if node is not None:
            node.destroy_node()
        raise ScenarioError(f"{where}: {exc}") from exc
    return node


def check_finite(scenario: Scenario, skip: tuple[str, ...] = ()) -> None:
    for node_name in scenario.nodes:
        if node_name in skip:
            continue
        for name in non_finite(scenario.parameters[node_name]):
            value = flatten(scenario.parameters[node_name])[name]
            raise ScenarioError(
                f"scenario {scenario.path}: node '{node_name}': parameter '{name}': {value} is not finite "
                "(NaN or Inf)"
            )


def check_actuation(scenario: Scenario, skip: tuple[str, ...] = ()) -> None:
    """The plant and the project's controller must agree on how control reaches the ship:
    a plant on actuators with a controller on the ideal wrench (or the reverse) would only
    wait startup_timeout for commands nobody sends."""
    if "plant" not in scenario.nodes or "controller" not in scenario.nodes or "controller" in skip:
        return
    plant, controller = scenario.parameters["plant"], scenario.parameters["controller"]
    control_input = plant.get("control_input", "wrench")
    actuation = controller.get("actuation", {})
    actuation = actuation if isinstance(actuation, dict) else {}
    mode = actuation.get("mode", controller.get("actuation.mode", "none"))
    where = f"scenario {scenario.path}"
    if control_input == "actuators" and mode == "none":
        raise ScenarioError(
            f"{where}: plant control_input 'actuators' takes the actuators' commands, but the "
            "controller's actuation.mode is 'none' (it sends the ideal wrench): set actuation.mode "
            "to constraints or generalised"
        )
    if control_input != "actuators" and mode != "none":
        raise ScenarioError(
            f"{where}: controller actuation.mode '{mode}' sends actuator commands, but the plant's "
            f"control_input is '{control_input}': set control_input: actuators"
        )
    plant_file = plant.get("actuator_file", "")
    controller_file = actuation.get("actuator_file", controller.get("actuation.actuator_file", ""))
    if control_input == "actuators" and plant_file != controller_file:
        raise ScenarioError(
            f"{where}: plant actuator_file {plant_file!r} and controller actuation.actuator_file "
            f"{controller_file!r} differ: the controller allocates to the plant's actuators"
        )


# Packages whose source decides whether a scenario passes: a change to any file of them
# (or to rclpy) invalidates every cached pass.
_CHECKED_PACKAGES = (
    "ship_plant",
    "ship_controller",
    "ship_disturbance",
    "ship_sensors",
    "ship_recorder",
    "ship_bringup",
)


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ship_sil" / "validated"


def _source_digest(digest) -> None:
    import importlib.metadata
    import importlib.util

    for package in _CHECKED_PACKAGES:
        spec = importlib.util.find_spec(package)
        for folder in spec.submodule_search_locations or ():
            for path in sorted(Path(folder).rglob("*")):
                if path.suffix in (".py", ".yaml", ".yml", ".json") and "__pycache__" not in path.parts:
                    digest.update(str(path).encode() + b"\0" + path.read_bytes() + b"\0")
    for distribution in ("rclpy", "numba"):
        digest.update(importlib.metadata.version(distribution).encode())


def _file_values(value, found: list[str]) -> None:
    if isinstance(value, dict):
        for v in value.values():
            _file_values(v, found)
    elif isinstance(value, list):
        for v in value:
            _file_values(v, found)
    elif isinstance(value, str) and value and len(value) < 4096:
        found.append(value)


def cache_key(scenario: Scenario, overrides: dict, skip: tuple[str, ...]) -> str:
    """A digest of all a check depends on: the scenario file, the run's overrides (but the bag
    folder), the nodes skipped, every file a string parameter names (its bytes: a vessel file
    edited in place is checked again), and the source of the node packages."""
    digest = hashlib.sha256()
    digest.update(str(scenario.path.resolve()).encode() + b"\0" + scenario.path.read_bytes())
    relevant = {
        node: {k: v for k, v in values.items() if not (node == "recorder" and k == "output_dir")}
        for node, values in overrides.items()
    }
    digest.update(json.dumps([relevant, sorted(skip)], sort_keys=True, default=str).encode())
    strings: list[str] = []
    _file_values([scenario.parameters, relevant], strings)
    for text in strings:
        path = Path(text)
        with contextlib.suppress(OSError, ValueError):
            if path.is_file():
                digest.update(str(path.resolve()).encode() + b"\0" + path.read_bytes())
    _source_digest(digest)
    return digest.hexdigest()


def validate(
    scenario: Scenario,
    overrides: dict[str, dict[str, object]] | None = None,
    domain_id: int = 0,
    skip: tuple[str, ...] = (),
    use_cache: bool = True,
    building=None,
) -> None:
    """Raise ScenarioError naming the file, the node and the parameter at fault.

    skip: nodes not checked, those a run replaces by a program of the user's (--node).
    A pass is remembered (cache_dir(), keyed by cache_key: the same file, overrides and
    node source pass again without building the nodes, 2-4 s saved); a failure never is.
    building: called (no arguments) before the nodes are built, when they are.
    Building the nodes compiles their kernels into numba's cache (ship_plant.jit), which the
    node processes then load: a pass is remembered with the kernels' cache files and holds
    only while they all exist.  Otherwise (a fresh clone, another NUMBA_CACHE_DIR, a cleaned
    cache) the nodes would each compile at start, up to a minute on two cores, and the plant
    would give up on them after startup_timeout: the check builds them again, compiling here.
    """
    overrides = overrides or {}
    check_finite(scenario, skip)
    check_actuation(scenario, skip)
    key = None
    if use_cache and os.environ.get("SHIP_SIM_VALIDATE_CACHE", "1") != "0":
        with contextlib.suppress(OSError):
            key = cache_key(scenario, overrides, skip)
            if _kernels_cached(cache_dir() / key):
                return
    import rclpy

    if building is not None:
        building()
    with tempfile.TemporaryDirectory() as scratch:
        for node_name in scenario.nodes:
            if node_name in skip:
                continue
            extra = dict(overrides.get(node_name, {}))
            if node_name == "recorder":
                extra["output_dir"] = str(Path(scratch) / "bag")  # the check must not write the bag
                extra["live_port"] = 0  # nor serve the live view (its port is the run's recorder's)
            # quiet: the node processes will log all of this again
            args = node_arguments(scenario.path, extra)
            args[1:1] = ["--log-level", "fatal"]
            context = rclpy.Context()
            try:
                rclpy.init(args=args, context=context, domain_id=domain_id)
            except Exception as exc:  # rcl could not parse the file
                raise ScenarioError(f"scenario {scenario.path}: node '{node_name}': {exc}") from exc
            try:
                build_node(scenario, node_name, context, start_parameter_services=False).destroy_node()
            finally:
                context.try_shutdown()
    if key is not None:
        from ship_plant.jit import cache_index_files

        entry = {"scenario": str(scenario.path), "kernel_caches": cache_index_files()}
        with contextlib.suppress(OSError):
            cache_dir().mkdir(parents=True, exist_ok=True)
            (cache_dir() / key).write_text(json.dumps(entry, indent=1) + "\n")


def _kernels_cached(entry_path: Path) -> bool:
    """A remembered pass whose kernels' cache files all exist (validate)."""
    try:
        entry = json.loads(entry_path.read_text())
        return all(Path(f).is_file() for f in entry["kernel_caches"])
    except (OSError, ValueError, KeyError, TypeError):  # none, or of an older format: check again
        return False
