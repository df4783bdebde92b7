"""One sample of a sweep, in-process: the nodes' objects, the plant's lockstep, `ship-sim analyze` metrics.

A sample is the base scenario with some parameters replaced.  Its plant, controller and
disturbance node classes are built in-process (a private rclpy context with discovery
off, the scenario file and the sample's values as `-p` overrides: the code and the checks
of a node process), and their objects run the lockstep of the plant node
(ship_plant.plant_node): at t_k = k dt_ns the controller's ConstrainedMotionController.step
and the disturbance node's EnvironmentLoads.wrench answer the state, the plant integrates
rk4_step with control + (wind + wave) held.  This is ship_controller.closed_loop.simulate
with the disturbance node's loads, the plant's state checks and every series the bag
would hold; over DDS the same sample gives the same numbers bit for bit (tested by
`ship-sim sweep DIR --replay K`).

The metrics are analysis.metrics of a RunData built from these arrays as read_bag builds
it from a bag.  A sample whose state leaves the plant's state limits (or turns non-finite),
or whose wrench the plant would reject, is frozen there: its row says diverged, when and
why, and carries the metrics of what ran (as the bag of a plant that stopped with exit 6);
an exception in a sample is caught and reported in its row.  Neither touches other samples.
"""

from __future__ import annotations

import copy
import importlib
import itertools
import os
import tempfile
import threading
import time
import traceback
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

NS_PER_S = 1_000_000_000
WRENCH_KEYS = (
    "control/wrench",
    "control/constraint_wrench",
    "control/uncertainty_wrench",
    "disturbance/wrench",
    "disturbance/wind_wrench",
    "disturbance/wave_wrench",
)
# a baseline controller's control/analysis (labels baseline_fx ..): its law's wrench, as read_bag names it
BASELINE_KEY = "control/baseline_wrench"
# columns of a row that are no metric
ID_COLUMNS = (
    "index",
    "draw",
    "seed",
    "status",
    "diverged",
    "diverged_at_s",
    "reason",
    "steps",
    "eq40_margin",
    "wall_s",
)


class _Wire:
    """A publisher of a node built in-process whose messages go straight to a callback (a reader)."""

    def __init__(self, deliver) -> None:
        self.deliver = deliver

    def publish(self, msg) -> None:
        self.deliver(msg)


class Sensing:
    """The graph's chain odom -> sensors -> estimator -> odometry/filtered, in-process.

    The sensor and estimator node objects themselves: each plant state goes, as the sample its
    OdometryAnswerer reads of the plant's odometry (ship_graph.cdr.OdometrySample), into
    SensorNode.on_odom; what it publishes (the fixes, IMU samples, headings and
    `sensors/delivered`) goes into the EstimatorNode's own callbacks, in the order the sensor
    node publishes it, and what the estimator publishes on odometry/filtered is read
    back with the controller's state_reader.  So every formula, conversion (geodetic, ENU/FLU,
    quaternions) and message field is the nodes' code, and over DDS (keep-all readers, the
    estimator fusing a step once `sensors/delivered` says all of it arrived) the estimator gets
    the same messages in the same order.
    """

    def __init__(self, sensors, estimator, state_topic: str) -> None:
        from nav_msgs.msg import Odometry

        from ship_graph.messages import state_reader

        self.sensors, self.estimator = sensors, estimator
        sensors.streams = {
            stream: (_Wire(lambda m, s=stream: estimator._on_message(s, m)), builder)
            for stream, (_, builder) in sensors.streams.items()
        }
        sensors.delivered_pub = _Wire(estimator._on_delivered)
        estimator.ready = True  # its reader (the controller) is matched: in-process, always
        estimator.pub = _Wire(self._on_estimate)
        self.read = state_reader(state_topic)
        self.estimate: Odometry | None = None

    def _on_estimate(self, msg) -> None:
        self.estimate = msg

    def step(self, t_ns: int, x: np.ndarray) -> np.ndarray | None:
        """The plant's state x at t_ns through the sensors and the estimator: the estimate the
        estimator publishes at t_ns, as the controller reads it (None: it publishes none then)."""
        from ship_graph.cdr import OdometrySample

        self.estimate = None
        self.sensors.on_odom(OdometrySample(t_ns, x))
        return None if self.estimate is None else self.read(self.estimate)


@dataclass
class SampleObjects:
    """What the three nodes build from a scenario, and the plant's stepping parameters."""

    model: object  # ShipModel, the actual ship
    x0: np.ndarray
    dt_ns: int
    substeps: int
    duration_ns: int
    limits: dict[str, float]
    max_abs_wrench: float
    controller: object | None  # ConstrainedMotionController
    constraint_names: list[str]
    path: dict | None  # the path group as the controller's /diagnostics names it
    loads: object | None  # EnvironmentLoads
    eq40_margin: float = float("nan")  # gain_condition_margin at the plant's actual dM (NaN: no Q^u)
    controller_settings: tuple = ()  # (singular_pitch_margin, conflict_tolerance) of the controller node
    baseline: str = ""  # the baseline law when the controller is BaselineControllerNode's (BaselineStep)
    control_every: int = 1  # plant steps between control instants (the controller's control_period)
    sensing: Sensing | None = None  # the sensor and estimator nodes, when the scenario has them
    on_estimate: bool = False  # the controller reads odometry/filtered (else the plant's exact state)


@dataclass
class _Constraints:
    value: np.ndarray
    rate: np.ndarray


@dataclass
class _BaselineOutput:
    """A baseline law's step as ConstrainedMotionController.step's output: the total, no Q^c or Q^u."""

    total: np.ndarray
    constraint_force: None = None
    uncertainty_force: None = None
    constraints: _Constraints = None
    conditioning: float = float("nan")
    residual: float = float("nan")


class BaselineStep:
    """A baseline law (ship_controller.baseline_laws.BaselineLaw) as the engine steps a controller."""

    def __init__(self, law) -> None:
        self.law = law

    def step(self, x: np.ndarray, t: float) -> _BaselineOutput:
        return _BaselineOutput(np.asarray(self.law.step(x, t), dtype=float))


_VESSELS: dict[tuple[str, bytes], object] = {}  # (file, its bytes) -> VesselParameters


def _load_vessel_once(path=None):
    """ship_plant.vessel.load_vessel, each vessel file parsed once per process: a copy of the first
    result for the same file and contents (a file that cannot be read: load_vessel's own error)."""
    from ship_plant.vessel import default_vessel_file, load_vessel

    file = Path(path) if path else default_vessel_file()
    try:
        key = (str(file), file.read_bytes())
    except OSError:
        return load_vessel(path)
    if key not in _VESSELS:
        _VESSELS[key] = load_vessel(path)
    return copy.deepcopy(_VESSELS[key])


_PATCH_LOCK = threading.Lock()
_patch_depth = 0
_originals: list[tuple[object, object]] = []


@contextmanager
def _vessels_parsed_once(modules: list[str]):
    """While building a sample's nodes, their load_vessel is _load_vessel_once.

    Each of the three nodes reads the vessel file, and parsing its YAML was 60 % of building a
    sample (about 30 of 50 ms); the nodes get the same values, each its own copy.  Builds in
    several threads at once share one patch (the last one out restores the originals).
    """
    global _patch_depth
    with _PATCH_LOCK:
        if _patch_depth == 0:
            for name in modules:
                module = importlib.import_module(name)
                if hasattr(module, "load_vessel"):
                    _originals.append((module, module.load_vessel))
                    module.load_vessel = _load_vessel_once
            _patch_ros_entities()
        _patch_depth += 1
    try:
        yield
    finally:
        with _PATCH_LOCK:
            _patch_depth -= 1
            if _patch_depth == 0:
                for owner, original in _originals:
                    if isinstance(owner, type):
                        setattr(owner, original.__name__, original)
                    else:
                        owner.load_vessel = original
                _originals.clear()


class _Inert:
    """A publisher, subscription, timer, service or client of a node built in-process: it talks to no one.

    The in-process nodes never spin and what they would publish is nobody's input (discovery is
    off); creating and destroying their rcl entities was about half of building a sample.
    """

    def publish(self, *args, **kwargs) -> None:
        return None

    def get_subscription_count(self) -> int:
        return 0

    def get_publisher_count(self) -> int:
        return 0

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        return lambda *args, **kwargs: None


def _inert(self, *args, **kwargs) -> _Inert:
    return _Inert()


def _patch_ros_entities() -> None:
    """Inside _vessels_parsed_once (its lock held): the nodes' rcl entities are _Inert."""
    from rclpy.node import Node
    from rclpy.type_description_service import TypeDescriptionService

    for owner, name, replacement in (
        (Node, "create_publisher", _inert),
        (Node, "create_subscription", _inert),
        (Node, "create_timer", _inert),
        (Node, "create_service", _inert),
        (Node, "create_client", _inert),
        (TypeDescriptionService, "_start_service", lambda self: None),
    ):
        _originals.append((owner, owner.__dict__[name]))
        setattr(owner, name, replacement)


_builders = 0  # open building() blocks


@contextmanager
def building():
    """The builds inside share one rclpy context, shut down at the end (before any simulation).

    A context left open while a chunk simulates made its samples about 8 % slower in the Dask
    workers (its DDS participant's threads); one per block costs one participant per chunk.
    """
    global _builders, _CONTEXT
    with _CONTEXT_LOCK:
        _builders += 1
    try:
        yield
    finally:
        with _CONTEXT_LOCK:
            _builders -= 1
            if _builders == 0 and _CONTEXT is not None:
                _CONTEXT.try_shutdown()
                _CONTEXT = None


# the nodes a sample builds, in this order (the sensors and estimator take dt and periods from the first two)
BUILT_NODES = ("plant", "controller", "disturbance", "sensors", "estimator")
_MODULES: dict[str, dict[str, str]] = {}  # scenario file -> node name -> the module its node runs


def node_modules(scenario_path: Path) -> dict[str, str]:
    """The module of each of the scenario's nodes, as the runner picks it (ship_bringup.processes.node_module:
    a controller section with a `baseline` group is BaselineControllerNode's)."""
    from ship_bringup.processes import NODE_MODULES, node_module
    from ship_bringup.scenario import load_scenario

    key = str(scenario_path)
    if key not in _MODULES:
        parameters = load_scenario(key).parameters
        _MODULES[key] = {
            n: node_module(n, parameters.get(n)) for n in ("plant", "controller", "disturbance")
        } | {n: m for n, m in NODE_MODULES.items() if n not in ("plant", "controller", "disturbance")}
    return _MODULES[key]


def build(scenario_path: Path, overrides: dict[str, dict[str, object]]) -> SampleObjects:
    """The node classes built in-process with the scenario file and the overrides (ValueError naming why)."""
    modules = node_modules(scenario_path)
    names = [modules[n] for n in BUILT_NODES if n in overrides]
    with building(), _vessels_parsed_once(names):
        return _build(scenario_path, overrides, modules)


_CONTEXT = None  # the rclpy context of the nodes built in the open building() block
_CONTEXT_LOCK = threading.Lock()


def _shared_context():
    """One rclpy context (discovery off, no /rosout) for every node built in-process.

    A context per node cost a DDS participant each, three per sample; the nodes get their
    arguments (namespace, the scenario file, the sample's -p values) as their own cli_args,
    which gives them the same parameters as a context of their own.
    """
    global _CONTEXT
    import rclpy

    with _CONTEXT_LOCK:
        if _CONTEXT is None or not _CONTEXT.ok():
            context = rclpy.Context()
            old = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
            os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "OFF"  # these nodes talk to no one
            try:
                rclpy.init(
                    args=["--ros-args", "--log-level", "fatal", "--disable-rosout-logs"],
                    context=context,
                    domain_id=0,
                )
            finally:
                if old is None:
                    os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
                else:
                    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = old
            _CONTEXT = context
        return _CONTEXT


def _build(
    scenario_path: Path, overrides: dict[str, dict[str, object]], modules: dict[str, str]
) -> SampleObjects:

    from ship_bringup.processes import ros_arg
    from ship_bringup.validate import CLASSES_BY_MODULE, NODE_CLASSES

    nodes = {}
    try:
        for name in BUILT_NODES:
            if name not in overrides:
                continue
            args = ["--ros-args", "-r", "__ns:=/ship", "--params-file", str(scenario_path)]
            for key, value in (_chained(name, nodes) | overrides[name]).items():
                args += ["-p", f"{key}:={ros_arg(value)}"]
            module = importlib.import_module(modules[name])
            nodes[name] = getattr(module, CLASSES_BY_MODULE.get(modules[name], NODE_CLASSES[name]))(
                context=_shared_context(),
                cli_args=args,
                use_global_arguments=False,
                start_parameter_services=False,
            )
        plant = nodes["plant"]
        controller = nodes.get("controller")
        disturbance = nodes.get("disturbance")
        baseline = getattr(controller, "law_name", "") if controller is not None else ""
        timing = _timing(plant, controller, nodes.get("sensors"), nodes.get("estimator"))
        path = None
        if controller is not None and controller.path is not None:
            p = controller.path  # as _publish_diagnostics writes it and analysis reads it back
            path = {
                "curve": p.curve,
                "speed": float(f"{p.speed:.6g}") if isinstance(p.speed, float) else float(p.speed),
                "direction": int(p.direction),
                "speed_constraint": "surge" if baseline else p.speed_constraint,
            }
        if baseline:
            return SampleObjects(
                model=plant.model,
                x0=np.array(plant.x, dtype=float),
                dt_ns=plant.dt_ns,
                substeps=plant.substeps,
                duration_ns=plant.duration_ns,
                limits=dict(plant.limits),
                max_abs_wrench=plant.max_abs_wrench,
                controller=BaselineStep(controller.law),
                constraint_names=[],
                path=path,
                loads=disturbance.loads if disturbance is not None else None,
                baseline=baseline,
                **timing,
            )
        return SampleObjects(
            model=plant.model,
            x0=np.array(plant.x, dtype=float),
            dt_ns=plant.dt_ns,
            substeps=plant.substeps,
            duration_ns=plant.duration_ns,
            limits=dict(plant.limits),
            max_abs_wrench=plant.max_abs_wrench,
            controller=controller.controller if controller is not None else None,
            constraint_names=list(controller.compiled.names) if controller is not None else [],
            path=path,
            loads=disturbance.loads if disturbance is not None else None,
            controller_settings=(
                (controller.get_parameter("singular_pitch_margin").value, controller.conflict_tolerance)
                if controller is not None
                else ()
            ),
            eq40_margin=(
                controller.compensator.gains.gain_condition_margin(plant.model.mass_uncertainty)
                if controller is not None and controller.compensator is not None
                else float("nan")
            ),
            **timing,
        )
    finally:
        for node in nodes.values():
            node.destroy_node()


def _chained(name: str, built: dict) -> dict[str, object]:
    """What the runner's plan (ship_bringup.plan._chain_overrides) sets on the sensors and the
    estimator from the plant and the controller: the plant's dt, and the controller's
    control_period as the estimator's publish_period.  A sample's own values come after."""
    out: dict[str, object] = {}
    if name in ("sensors", "estimator") and "plant" in built:
        out["dt"] = built["plant"].get_parameter("dt").value
    if name == "estimator" and "controller" in built:
        period = built["controller"].get_parameter("control_period").value
        if period:
            out["publish_period"] = float(period)
    return out


def _timing(plant, controller, sensors, estimator) -> dict[str, object]:
    """control_every, sensing and on_estimate of a sample's nodes (see SampleObjects)."""
    from ship_graph.topics import FILTERED_ODOM_TOPIC

    if controller is None:
        return {}
    every = max(1, controller.control_period_ns // plant.dt_ns)
    if every * plant.dt_ns != max(controller.control_period_ns, plant.dt_ns):
        raise ValueError(
            f"controller.control_period {controller.control_period_ns / NS_PER_S:g} s is not a whole "
            f"number of the plant's dt {plant.dt_ns / NS_PER_S:g} s"
        )
    on_estimate = controller.state_topic == FILTERED_ODOM_TOPIC
    if on_estimate and (sensors is None or estimator is None):
        raise ValueError("controller.state_topic odometry/filtered needs the sensors and the estimator")
    # a controller on the exact state: the sensors and the estimator change nothing the run
    # records (docs/sensors.md: the same cross-track to the last digit), so they are not stepped
    sensing = Sensing(sensors, estimator, controller.state_topic) if on_estimate else None
    return {"control_every": int(every), "sensing": sensing, "on_estimate": on_estimate}


def state_fault(x: np.ndarray, limits: dict[str, float]) -> str | None:
    """The plant node's check_state (ship_plant.state_limits): why x ends a run, or None."""
    from ship_plant.state_limits import STATE_LIMITS, beyond_limits

    fault = beyond_limits(x, limits)
    if fault is None:
        return None
    name, value = fault
    if name == "finite":
        return "the state is not finite"
    _, quantity, unit = STATE_LIMITS[name]
    return f"{name} {quantity} = {value:.4g} {unit} beyond state_limits.{name} = {limits[name]:g} {unit}"


def wrench_fault(name: str, tau: np.ndarray, max_abs: float) -> str | None:
    """What the plant's wrench_rejection would refuse (the graph would then hold the last wrench)."""
    if float(np.abs(tau).max()) <= max_abs:  # one reduction: False for NaN too
        return None
    if not np.all(np.isfinite(tau)):
        return f"{name} is not finite"
    return f"{name} has a component beyond max_abs_wrench = {max_abs:g}"


@dataclass
class SampleRun:
    t: np.ndarray
    states: np.ndarray
    errors: np.ndarray | None  # [h0, h0_rate, ..., conditioning, residual] per step
    error_labels: list[str]
    wrenches: dict[str, np.ndarray]
    diverged_at_s: float | None = None
    reason: str = ""


def simulate(objects: SampleObjects) -> SampleRun:
    """The lockstep of the plant node with the controller and the disturbance node answering each step."""
    from ship_plant.integration import rk4_step

    o = objects
    steps = o.duration_ns // o.dt_ns if o.duration_ns > 0 else 0
    dt = o.dt_ns / NS_PER_S
    x = o.x0
    t_rows, x_rows, e_rows = [], [], []
    w_rows = {k: [] for k in WRENCH_KEYS}
    zero = np.zeros(6)
    diverged_at, reason = None, ""
    control = zero
    between = None  # the rows of a step between control instants: NaN, none in the bag (run_data)
    for k in range(steps + 1):
        t = k * o.dt_ns / NS_PER_S
        t_rows.append(t)
        x_rows.append(x)
        estimate = o.sensing.step(k * o.dt_ns, x) if o.sensing is not None else None
        instant = k % o.control_every == 0
        if o.controller is not None and instant:
            if o.on_estimate and estimate is None:
                raise RuntimeError(f"t = {t:.3f} s: a control instant without an estimate")
            out = o.controller.step(estimate if o.on_estimate else x, t)
            control = out.total  # held by the plant until the next control instant
            w_rows["control/wrench"].append(control)
        elif o.controller is not None:
            between = between if between is not None else np.full(6, np.nan)
            w_rows["control/wrench"].append(between)
        if o.controller is not None and not o.baseline and instant:
            w_rows["control/constraint_wrench"].append(out.constraint_force)
            w_rows["control/uncertainty_wrench"].append(out.uncertainty_force)
            e_rows.append(
                np.concatenate(
                    [
                        np.column_stack([out.constraints.value, out.constraints.rate]).ravel(),
                        [out.conditioning, out.residual],
                    ]
                )
            )
        elif o.controller is not None and not o.baseline:
            w_rows["control/constraint_wrench"].append(between)
            w_rows["control/uncertainty_wrench"].append(between)
            e_rows.append(np.full(2 * len(o.constraint_names) + 2, np.nan))
        disturbance = zero
        if o.loads is not None:
            wind, wave = o.loads.wrench(x, t)
            disturbance = wind + wave
            w_rows["disturbance/wind_wrench"].append(wind)
            w_rows["disturbance/wave_wrench"].append(wave)
            w_rows["disturbance/wrench"].append(disturbance)
        if k == steps:
            break
        fault = wrench_fault("control/wrench", control, o.max_abs_wrench) or wrench_fault(
            "disturbance/wrench", disturbance, o.max_abs_wrench
        )
        if fault is None:
            x_next = rk4_step(o.model.state_derivative, x, control + disturbance, dt, o.substeps)
            fault = state_fault(x_next, o.limits)
            if fault is not None:
                fault = f"after step {k + 1}: {fault}"
        if fault is not None:
            diverged_at, reason = t, fault
            break
        x = x_next
    labels = [f"{n}{s}" for n in o.constraint_names for s in ("", "_rate")] + ["conditioning", "residual"]
    # a wrench that is not finite, or beyond max_abs_wrench, is not applied and not analysed (read_bag)
    wrenches = {}
    for key, rows in w_rows.items():
        if rows:
            wrenches[key] = np.array(rows)
    if o.baseline and "control/wrench" in wrenches:
        wrenches[BASELINE_KEY] = wrenches["control/wrench"].copy()
    errors = np.array(e_rows) if e_rows else None
    return SampleRun(np.array(t_rows), np.array(x_rows), errors, labels, wrenches, diverged_at, reason)


def batch_controller(objects: list[SampleObjects]):
    """One ConstrainedMotionController for the N ships (step_batch), or None when they cannot share one.

    They can when their controllers differ only in numbers: the same nominal model, constraint
    structure (CompiledConstraints.stack: each ship its own alpha, beta, constants), switching
    function and discretisation, margins; the compensator then holds N states and N gains.
    """
    from ship_controller.constraints import CompiledConstraints
    from ship_controller.control_law import ConstrainedMotionController
    from ship_controller.uncertainty_control import UncertaintyCompensator

    controllers = [o.controller for o in objects]
    if any(c is None for c in controllers) or any(o.baseline for o in objects):
        return None
    first, comps = controllers[0], [c.compensator for c in controllers]
    if any(o.controller_settings != objects[0].controller_settings for o in objects):
        return None
    if any(not np.array_equal(c.nominal.params, first.nominal.params) for c in controllers):
        return None
    c0 = comps[0]
    if any((c is None) != (c0 is None) for c in comps):
        return None
    if c0 is not None and any(
        (c.kind, c.implicit) != (c0.kind, c0.implicit) or not np.array_equal(c.M, c0.M) or c.ships != 1
        for c in comps
    ):
        return None
    try:
        constraints = CompiledConstraints.stack([c.constraints for c in controllers])
    except Exception:  # different structures: no shared kernel
        return None
    compensator = None
    if c0 is not None:
        form = "implicit" if c0.implicit else "explicit"
        compensator = UncertaintyCompensator(c0.M, [c.gains for c in comps], c0.kind, form, ships=len(comps))
    margin, tolerance = objects[0].controller_settings
    return ConstrainedMotionController(first.nominal, constraints, compensator, margin, tolerance)


def simulate_batch(objects: list[SampleObjects]) -> list[SampleRun]:
    """N samples stepped together along a batch axis of N ships.

    Ship i gets exactly what simulate(objects[i]) gives, bit for bit (tested): every kernel
    here runs the same per-ship code for each row as its one-ship wrapper does for one ship.
    - the controller: one step_batch of the compiled controller for the N ships when their
      controllers differ only in numbers (batch_controller); else one step_batch per baseline
      law and curve (baseline_laws.stack_laws: the laws are batch-first) and each other ship's
      own step;
    - the wind: batch_gust_step advances every ship's gust process (its own stream of
      normals, drawn GUST_BLOCK at a time), batch_wind_load the ships with the same windage,
      at each ship's mean speed + gust as EnvironmentLoads.wind has them; the waves:
      batch_morison_load per group of ships with the same hull strips and number of sea
      components (no padding);
    - the plant: batch_rk4_step with each ship's model row (dM, dQ, current).
    Everything the single run records is written into (steps + 1, N, ...) arrays.  While every
    ship is live a step is a few kernel calls on whole arrays, no loop over the ships.  A ship
    that diverges is frozen at that step and leaves the wind, waves and plant; its row of a
    shared controller is still computed on its last state, and ignored.  At the end each
    ship's EnvironmentLoads holds its gust speed, last time and unused normals, as after its
    single run.
    """
    from ship_controller.baseline_laws import stack_laws
    from ship_disturbance.morison import batch_morison_load
    from ship_disturbance.waves import SEA_COLUMNS
    from ship_disturbance.wind import GUST_BLOCK, batch_gust_step, batch_wind_load
    from ship_plant.dynamics import STATE_SIZE
    from ship_plant.integration import batch_rk4_step
    from ship_plant.kinematics import quaternion_to_euler

    if not objects:
        return []
    alone = [i for i, o in enumerate(objects) if o.sensing is not None or o.control_every != 1]
    if alone:  # on estimated state or multi-rate: each its own loop (its filter is one ship's anyway)
        rest = [i for i in range(len(objects)) if i not in set(alone)]
        runs = dict(zip(rest, simulate_batch([objects[i] for i in rest]), strict=True))
        runs |= {i: simulate(objects[i]) for i in alone}
        return [runs[i] for i in range(len(objects))]
    first = objects[0]
    if any(
        (o.dt_ns, o.substeps, o.duration_ns) != (first.dt_ns, first.substeps, first.duration_ns)
        for o in objects
    ):
        return [simulate(o) for o in objects]  # one time grid per batch
    n = len(objects)
    steps = first.duration_ns // first.dt_ns if first.duration_ns > 0 else 0
    dt = first.dt_ns / NS_PER_S
    params = np.ascontiguousarray(np.vstack([o.model.params for o in objects]))
    X = np.ascontiguousarray(np.array([o.x0 for o in objects], dtype=float).reshape(n, STATE_SIZE))
    active = np.ones(n, dtype=bool)
    n_active = n
    everyone = np.arange(n)
    length = np.full(n, steps + 1)  # steps recorded per ship
    ends: list[tuple[float | None, str]] = [(None, "")] * n
    loaded = np.array([o.loads is not None for o in objects])
    waves: dict[tuple, list[int]] = {}
    winds: dict[bytes, list[int]] = {}
    for i in np.nonzero(loaded)[0].tolist():
        loads = objects[i].loads
        if loads.waves.amplitude.size:
            strips = loads.strips
            key = (
                strips.packed.tobytes(),
                strips.runs.tobytes(),
                strips.coefficients.tobytes(),
                loads.waves.packed.shape[0],
            )
            waves.setdefault(key, []).append(i)
        if loads.conditions.wind_enabled:
            winds.setdefault(loads.windage.packed.tobytes(), []).append(i)
    seas = {
        key: np.ascontiguousarray(
            np.stack([objects[i].loads.waves.packed for i in members]).reshape(len(members), -1, SEA_COLUMNS)
        )
        for key, members in waves.items()
    }
    wave_groups = [
        (np.array(members), seas[key], objects[members[0]].loads.strips) for key, members in waves.items()
    ]
    wind_groups = [
        (np.array(members), objects[members[0]].loads.windage.packed) for members in winds.values()
    ]
    windy = np.zeros(n, dtype=bool)
    for members, _ in wind_groups:
        windy[members] = True
    # each ship's EnvironmentLoads.wind state as arrays: gust process, mean speed, last time (NaN: none)
    gusts = [o.loads.gusts if o.loads is not None else None for o in objects]
    gust_speed = np.array([g.speed if g is not None else 0.0 for g in gusts], dtype=float)
    gust_sigma = np.array([g.sigma if g is not None else 0.0 for g in gusts], dtype=float)
    gust_time = np.array([g.correlation_time if g is not None else 1.0 for g in gusts], dtype=float)
    mean_speed = np.array([o.loads.conditions.wind_speed if o.loads is not None else 0.0 for o in objects])
    last_t = np.array(
        [o.loads._last_t if o.loads is not None and o.loads._last_t is not None else np.nan for o in objects],
        dtype=float,
    )
    normals = np.zeros((n, GUST_BLOCK))
    cursor = np.full(n, GUST_BLOCK, dtype=np.int64)  # nothing drawn yet
    drawn = np.zeros(n, dtype=bool)
    directions = np.array(
        [o.loads.conditions.wind_direction if o.loads is not None else 0.0 for o in objects]
    )
    max_abs = np.array([o.max_abs_wrench for o in objects])
    limits = np.array(
        [[o.limits[q] for q in ("speed", "angular_rate", "heave", "distance")] for o in objects]
    )
    shared = batch_controller(objects)
    m = len(first.constraint_names)
    with_controller = [i for i, o in enumerate(objects) if o.controller is not None]
    if shared is None and len({len(objects[i].constraint_names) for i in with_controller}) > 1:
        return [simulate(o) for o in objects]  # error rows of one width per batch
    if shared is None and with_controller:
        m = len(objects[with_controller[0]].constraint_names)
    # the baseline laws: the ships of one law on one curve as one law of N ships (stack_laws)
    baselines: dict[tuple, list[int]] = {}
    if shared is None:
        for i in with_controller:
            if objects[i].baseline:
                baselines.setdefault(objects[i].controller.law.batch_key, []).append(i)
    baseline_groups = [
        (np.array(members), stack_laws([objects[i].controller.law for i in members]))
        for members in baselines.values()
    ]
    one_by_one = [i for i in with_controller if not objects[i].baseline]
    T = np.array([k * first.dt_ns / NS_PER_S for k in range(steps + 1)])  # as the loops compute t
    states = np.zeros((steps + 1, n, STATE_SIZE))
    record = {key: np.zeros((steps + 1, n, 6)) for key in WRENCH_KEYS}
    errors = np.zeros((steps + 1, n, 2 * m + 2))
    control = np.zeros((n, 6))
    wind = np.zeros((n, 6))
    wave = np.zeros((n, 6))
    for k in range(steps + 1):
        t = float(T[k])
        if n_active == 0:
            break
        everyone_live = n_active == n
        live = everyone if everyone_live else np.nonzero(active)[0]
        states[k] = X
        if shared is not None:
            out = shared.step_batch(X, t)
            control[:] = out.total
            record["control/constraint_wrench"][k] = out.constraint_force
            record["control/uncertainty_wrench"][k] = out.uncertainty_force
            errors[k, :, : 2 * m] = np.stack([out.constraints.value, out.constraints.rate], axis=2).reshape(
                n, 2 * m
            )
            errors[k, :, 2 * m] = out.conditioning
            errors[k, :, 2 * m + 1] = out.residual
        else:
            for members, law in baseline_groups:  # a frozen ship's row is computed on its last state, ignored
                control[members] = law.step_batch(X[members], t)
            for i in one_by_one:
                if active[i]:
                    o = objects[i].controller.step(X[i].copy(), t)
                    control[i] = o.total
                    record["control/constraint_wrench"][k, i] = o.constraint_force
                    record["control/uncertainty_wrench"][k, i] = o.uncertainty_force
                    errors[k, i] = np.concatenate(
                        [
                            np.column_stack([o.constraints.value, o.constraints.rate]).ravel(),
                            [o.conditioning, o.residual],
                        ]
                    )
        record["control/wrench"][k] = control
        # EnvironmentLoads.wrench of each ship: the wind (its gusts advance by t - last t), then the waves
        wind[:] = 0.0
        wave[:] = 0.0
        if wind_groups:
            stepping = windy & active & ~np.isnan(last_t)
            gust_dt = np.where(stepping, np.maximum(0.0, t - np.where(stepping, last_t, t)), 0.0)
            refill = (cursor >= GUST_BLOCK) & (gust_sigma > 0) & (gust_dt > 0)
            for i in np.nonzero(refill)[0].tolist():
                normals[i] = gusts[i].normals(GUST_BLOCK)
                cursor[i], drawn[i] = 0, True
            batch_gust_step(gust_speed, gust_sigma, gust_time, gust_dt, normals, cursor)
            for members, windage in wind_groups:
                ships = members if everyone_live else members[active[members]]
                if not ships.size:
                    continue
                x = X[ships]
                psi = np.ascontiguousarray(quaternion_to_euler(x[:, 3:7])[:, 2])
                wind[ships] = batch_wind_load(
                    windage,
                    np.ascontiguousarray(x[:, 7:]),
                    psi,
                    mean_speed[ships] + gust_speed[ships],
                    directions[ships],
                )
        last_t[loaded & active] = t
        for members, sea, strips in wave_groups:
            if not everyone_live:
                rows = active[members]
                if not rows.any():
                    continue
                if not rows.all():
                    members, sea = members[rows], np.ascontiguousarray(sea[rows])
            wave[members] = batch_morison_load(
                strips.packed, strips.runs, strips.coefficients, sea, np.ascontiguousarray(X[members]), t
            )
        disturbance = wind + wave
        record["disturbance/wind_wrench"][k] = wind
        record["disturbance/wave_wrench"][k] = wave
        record["disturbance/wrench"][k] = disturbance
        if k == steps:
            break
        # the plant's checks, vectorised; a ship they flag gets the exact one-ship check and its message
        with np.errstate(invalid="ignore"):
            fine = (np.abs(control[live]).max(axis=1) <= max_abs[live]) & (
                np.abs(disturbance[live]).max(axis=1) <= max_abs[live]
            )
        go = live
        if not fine.all():
            keep = fine.copy()
            for j in np.nonzero(~fine)[0].tolist():
                i = int(live[j])
                fault = wrench_fault("control/wrench", control[i], objects[i].max_abs_wrench) or wrench_fault(
                    "disturbance/wrench", disturbance[i], objects[i].max_abs_wrench
                )
                if fault is None:
                    keep[j] = True
                else:
                    ends[i], active[i], length[i] = (t, fault), False, k + 1
                    n_active -= 1
            go = live[keep]
        if go.size:
            whole = go.size == n
            tau = control + disturbance if whole else np.ascontiguousarray(control[go] + disturbance[go])
            stepped = batch_rk4_step(
                params if whole else params[go],
                X if whole else np.ascontiguousarray(X[go]),
                tau,
                dt,
                first.substeps,
            )
            with np.errstate(invalid="ignore", over="ignore"):
                within = (
                    np.all(np.isfinite(stepped), axis=1)
                    & (np.sqrt(np.sum(stepped[:, 7:10] ** 2, axis=1)) < 0.999 * limits[go, 0])
                    & (np.sqrt(np.sum(stepped[:, 10:13] ** 2, axis=1)) < 0.999 * limits[go, 1])
                    & (np.abs(stepped[:, 2]) < 0.999 * limits[go, 2])
                    & (np.hypot(stepped[:, 0], stepped[:, 1]) < 0.999 * limits[go, 3])
                )
            if whole:
                X = stepped
            else:
                X[go] = stepped
            if not within.all():
                for j in np.nonzero(~within)[0].tolist():
                    i = int(go[j])
                    fault = state_fault(stepped[j], objects[i].limits)
                    if fault is not None:
                        ends[i], active[i], length[i] = (t, f"after step {k + 1}: {fault}"), False, k + 1
                        n_active -= 1
                        X[i] = states[k, i]  # frozen at its last state
    # each ship's loads as its single run leaves them
    for i, g in enumerate(gusts):
        if g is None:
            continue
        g.speed = float(gust_speed[i]) if g.sigma > 0 else g.speed
        if drawn[i]:
            g.unread(normals[i, cursor[i] :])
        objects[i].loads._last_t = None if np.isnan(last_t[i]) else float(last_t[i])
    runs = []
    for i, o in enumerate(objects):
        r = slice(0, int(length[i]))
        labels = [f"{c}{s}" for c in o.constraint_names for s in ("", "_rate")] + ["conditioning", "residual"]
        keys = [
            k
            for k in WRENCH_KEYS
            if (
                k.startswith("control")
                and o.controller is not None
                and (k == "control/wrench" or not o.baseline)
            )
            or (k.startswith("disturbance") and o.loads is not None)
        ]
        wrenches = {key: record[key][r, i].copy() for key in keys}
        if o.baseline and o.controller is not None:
            wrenches[BASELINE_KEY] = wrenches["control/wrench"].copy()
        e = errors[r, i].copy() if o.controller is not None and not o.baseline else None
        runs.append(SampleRun(T[r].copy(), states[r, i].copy(), e, labels, wrenches, *ends[i]))
    return runs


def run_data(run: SampleRun, name: str, path: dict | None, max_abs_wrench: float):
    """The analysis.RunData that read_bag would build from this run's bag."""
    from ship_analysis.analysis import RunData, Series

    t = run.t
    wrenches = {}
    for key, values in run.wrenches.items():
        good = np.all(np.isfinite(values), axis=1) & np.all(np.abs(values) <= max_abs_wrench, axis=1)
        if np.any(good):
            wrenches[key] = Series(t[: len(values)][good], values[good])
    errors = None
    if run.errors is not None:
        good = np.all(np.isfinite(run.errors), axis=1)
        if np.any(good):
            errors = Series(t[: len(run.errors)][good], run.errors[good])
    good = np.all(np.isfinite(run.states), axis=1)
    return RunData(
        name=name,
        odom=Series(t[good], run.states[good]),
        constraint_errors=errors,
        constraint_labels=run.error_labels if errors is not None else [],
        wrenches=wrenches,
        path=path,
    )


def flat_metrics(summary: dict) -> dict[str, float]:
    """analysis.metrics -> {'path_error.late_max_abs': ..., ...}: numbers only (None: NaN)."""
    out: dict[str, float] = {}

    def walk(prefix: str, value) -> None:
        if isinstance(value, dict):
            for key, v in value.items():
                walk(f"{prefix}.{key}" if prefix else str(key), v)
        elif value is None:
            out[prefix] = float("nan")
        elif isinstance(value, bool):
            out[prefix] = float(value)
        elif isinstance(value, (int, float)):
            out[prefix] = float(value)

    for key, value in summary.items():
        if key in ("name", "messages", "skipped"):
            continue
        if key == "path" and isinstance(value, dict):  # the curve and its strings: not metrics
            value = {
                k: v for k, v in value.items() if isinstance(v, (int, float)) and not isinstance(v, bool)
            }
        walk(key, value)
    return out


def _row_of(task: dict) -> dict:
    row = {"index": task["index"], "draw": task["draw"], "seed": task["seed"]} | task.get("labels", {})
    return row | {f"param.{k}": v for k, v in task["parameters"].items()}


def _finish(row: dict, objects: SampleObjects, run: SampleRun, task: dict) -> dict:
    from ship_analysis.analysis import metrics

    data = run_data(run, f"sample-{task['index']}", objects.path, objects.max_abs_wrench)
    row |= {
        "status": "diverged" if run.diverged_at_s is not None else "ok",
        "diverged": run.diverged_at_s is not None,
        "diverged_at_s": float("nan") if run.diverged_at_s is None else run.diverged_at_s,
        "reason": run.reason,
        "steps": len(run.t),
        "eq40_margin": objects.eq40_margin,
    }
    row |= {f"metric.{k}": v for k, v in flat_metrics(metrics(data)).items()}
    if "score" in task:  # a benchmark's run (ship_sweep.benchmark): its metrics from the batch state
        from ship_analysis.scoring import score, track

        spec = task["score"]
        tau = run.wrenches.get("control/wrench", np.zeros((len(run.t), 6)))
        n = min(len(run.t), len(tau))
        row |= {
            f"score.{k}": v
            for k, v in score(
                run.t[:n], run.states[:n], tau[:n], spec, spec["corridor"], run.diverged_at_s
            ).items()
        }
        row |= track(run.t[:n], run.states[:n], spec)
    return row


def _failed(row: dict, exc: BaseException) -> dict:
    lines = traceback.format_exception_only(type(exc), exc)
    return row | {
        "status": "error",
        "diverged": True,
        "diverged_at_s": float("nan"),
        "reason": " ".join("".join(lines).split())[:2000],
        "steps": 0,
        "eq40_margin": float("nan"),
    }


_SCENARIO_FILES: dict[str, Path] = {}  # the scenario text -> this process's file of it
_scratch: tempfile.TemporaryDirectory | None = None
_written = itertools.count()


def _scenario_file(text: str) -> Path:
    """The base scenario as a file, written once per process and text (the samples of a sweep share it)."""
    global _scratch
    path = _SCENARIO_FILES.get(text)
    if path is None or not path.exists():
        if _scratch is None or not Path(_scratch.name).exists():
            _scratch = tempfile.TemporaryDirectory(prefix="ship-sweep-")  # removed when the process ends
        path = Path(_scratch.name) / f"base-{next(_written)}.yaml"
        path.write_text(text, encoding="utf-8")
        _SCENARIO_FILES[text] = path
    return path


def build_task(task: dict) -> SampleObjects:
    return build(_scenario_file(task["scenario_text"]), task["overrides"])


def run_sample(task: dict) -> dict:
    """One row: the sample's ids, its parameters, diverged/status, every metric. Never raises."""
    start = time.perf_counter()
    row = _row_of(task)
    try:
        objects = build_task(task)
        row = _finish(row, objects, simulate(objects), task)
    except Exception as exc:  # a sample that cannot run is a row too: it poisons nothing
        row = _failed(row, exc)
    row["wall_s"] = time.perf_counter() - start
    return row


def run_batch(tasks: list[dict]) -> list[dict]:
    """The samples of a chunk stepped together (simulate_batch); rows as run_sample's, in order.

    wall_s is the chunk's wall time shared out equally.
    """
    start = time.perf_counter()
    rows = [_row_of(task) for task in tasks]
    built: dict[int, SampleObjects] = {}
    with building():
        for i, task in enumerate(tasks):
            try:
                built[i] = build_task(task)
            except Exception as exc:
                rows[i] = _failed(rows[i], exc)
    try:
        runs = simulate_batch(list(built.values()))
        for (i, objects), run in zip(built.items(), runs, strict=True):
            try:
                rows[i] = _finish(rows[i], objects, run, tasks[i])
            except Exception as exc:
                rows[i] = _failed(rows[i], exc)
    except Exception:  # the batch failed as a whole: each sample on its own, so one cannot spoil the rest
        for i in built:
            rows[i] = run_sample(tasks[i])
    share = (time.perf_counter() - start) / max(1, len(tasks))
    for row in rows:
        row.setdefault("wall_s", share)
    return rows


def run_chunk(tasks: list[dict], batch: bool = False) -> list[dict]:
    """The Dask task: the samples of a chunk one after another, or stepped together (batch)."""
    return run_batch(tasks) if batch else [run_sample(task) for task in tasks]
