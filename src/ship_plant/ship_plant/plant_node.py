"""The plant node: the 'actual ship'.  Integrates the 6-DOF model, publishes Odometry and /clock.

Lockstep (default): step k publishes odom and /clock stamped t_k, waits for every required
input wrench stamped t_k, integrates to t_{k+1} with their sum held, and repeats.
Real time: steps on a wall-clock timer with the latest wrenches.

control_input 'actuators' replaces the control wrench by actuator commands, VRX's way: one
std_msgs/Float64 per thrust and per angle (thrusters/<name>/thrust, thrusters/<name>/pos),
the set and its limits from actuator_file (ship_plant.actuators).  A Float64 has no stamp:
in lockstep the first command on each topic after step k's odometry is step k's, and one
that reached the plant before it never is (a second command of step k-1 is a counted
duplicate).  The plant applies each actuator's lag, rate limit and bounds, and publishes
what they delivered.

Every ending says why, by the exit code (ship_graph.lifecycle.PLANT_EXIT_REASONS) and one log line
"stopped at t = X s of D s: <reason>": the plant checks its own state every step, ends
after max_missing_steps consecutive steps without a required input, and stops when a
second publisher of its odometry or of /clock appears on the domain.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension

from ship_graph.cdr import OdometryEncoder, encode_clock, parse_wrench_stamped
from ship_graph.lifecycle import PLANT_EXIT_REASONS, SHUTDOWN, SHUTDOWN_SIGNAL, run_node, spin_until
from ship_graph.messages import NS_PER_S, make_wrench, ns_to_stamp, wrench_values_rejection
from ship_graph.parameters import declare
from ship_graph.topics import (
    ACCEPTED_INPUTS,
    ACCEPTED_WRENCH_LABELS,
    ACCEPTED_WRENCHES_TOPIC,
    ALL_READER_QOS,
    BODY_FRAME_ID,
    CONTROL_WRENCH_TOPIC,
    DEFAULT_NAMESPACE,
    DISTURBANCE_WRENCH_TOPIC,
    FILTERED_ODOM_TOPIC,
    ODOM_TOPIC,
    WORLD_FRAME_ID,
    WRITER_QOS,
    publishers_on_graph,
)

from .actuators import ActuatorSet, load_actuator_set
from .dynamics import ShipModel, make_state
from .integration import rk4_step, warm_up
from .kinematics import quaternion_to_rotation
from .state_limits import STATE_LIMITS, beyond_limits
from .vessel import load_vessel

INPUT_TOPICS = {"control": CONTROL_WRENCH_TOPIC, "disturbance": DISTURBANCE_WRENCH_TOPIC}
CONTROL_INPUTS = ("wrench", "actuators")
# control_input 'actuators': what each actuator delivered (one joint per actuator: position
# = its angle in rad, effort = its thrust in N) and their generalised force, each step.
ACTUATOR_STATE_TOPIC = "actuators/delivered"
ACTUATOR_WRENCH_TOPIC = "actuators/wrench"
TIMEOUT_POLICIES = ("hold", "zero", "stop")
# How long the plant's wait polls its input readers after taking a message before it hands
# back to the executor (PlantNode._take_inputs): longer than a flood's gap between messages,
# short against a step.
BURST_QUIET_S = 0.0005
# How often (wall time) the lockstep looks at the graph for a foreign publisher of the plant's
# odometry or /clock (or a second one of an input): at most this long after one appears, the run
# stops (exit 8).  Each look is 2-4 graph counts of 2-3 us; looked at every wake of the wait and
# after every step they were 5-8 % of the plant's time.
GRAPH_LOOK_S = 0.01
# Once a client sent two commands in a step: the quiet the plant waits for before each step,
# and the most it waits (PlantNode._wait_for_trailing_commands).
COMMAND_GRACE_S = 0.003
COMMAND_GRACE_MAX_S = 0.02


def message_type_name(msg_type: type) -> str:
    """'std_msgs/msg/Float64' for std_msgs.msg.Float64, as the ROS graph names topic types."""
    return f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"


class RunEndedError(Exception):
    """The plant must stop: code is its exit code (PLANT_EXIT_REASONS), the message says why."""

    def __init__(self, code: int, message: str) -> None:
        super().__init__(message)
        self.code = code


class ThrottledLog:
    """One warning per key per simulated second, with the count of those it held back."""

    def __init__(self, logger, period_ns: int = NS_PER_S) -> None:
        self.logger, self.period_ns = logger, period_ns
        self.last_ns: dict[str, int] = {}
        self.held: dict[str, int] = {}

    def warning(self, key: str, t_ns: int, message: str) -> None:
        last = self.last_ns.get(key)
        if last is not None and 0 <= t_ns - last < self.period_ns:
            self.held[key] = self.held.get(key, 0) + 1
            return
        held = self.held.pop(key, 0)
        self.last_ns[key] = t_ns
        self.logger.warning(message + (f" ({held} more like it not logged)" if held else ""))


@dataclass
class InputChannel:
    """One input (a wrench, or one actuator command): the latest accepted value and the counts
    for /diagnostics."""

    name: str
    topic: str
    required: bool
    value: np.ndarray  # (6,) wrench, or (1,) actuator command
    stamp_ns: int = -1  # stamp of the accepted wrench; a command: the step it was taken for
    received_wall: float = -np.inf
    accepted: int = 0
    missing: int = 0  # lockstep steps that timed out waiting for this input
    stale: int = 0  # real-time steps that found the wrench older than the staleness limit
    rejected: int = 0
    duplicates: int = 0  # valid wrenches for a step that already had one (the first wins)
    last_rejection: str = ""  # why the latest rejected wrench was rejected
    rejected_by_reason: dict[str, int] = field(default_factory=dict)
    subscription: object = None
    handler: Callable[[object], None] | None = None  # takes one message of subscription
    clipped: int = 0  # actuator commands beyond the actuator's bounds (applied clipped)

    @property
    def kind(self) -> str:
        return "wrench" if self.value.size == 6 else "command"


class PlantNode(Node):
    def __init__(self, **node_options) -> None:
        super().__init__("plant", namespace=DEFAULT_NAMESPACE, **node_options)
        p = self._declare_parameters()
        self._validate(p)
        self.dt_ns = round(p["dt"] * NS_PER_S)
        # multi-rate: the control is awaited every control_every steps and held in between
        self.control_every = max(1, round(p["control_period"] / p["dt"]))
        self.substeps = p["substeps"]
        self.duration_ns = round(p["duration"] * NS_PER_S)
        self.mode = p["time_mode"]
        self.input_timeout = p["input_timeout"]
        self.startup_timeout = p["startup_timeout"]
        self.graph_settle = p["graph_settle"]
        self.timeout_policy = p["timeout_policy"]
        self.staleness_limit = p["staleness_limit"]
        self.max_abs_wrench = p["max_abs_wrench"]
        self.observers = p["observers"]
        self.max_missing_steps = p["max_missing_steps"]
        self.extra_input_publishers = p["extra_input_publishers"]
        self.limits = {k: p[f"state_limits.{k}"] for k in STATE_LIMITS}
        self.consecutive_missing = 0
        self.logs = ThrottledLog(self.get_logger())
        self.world_frame_id, self.body_frame_id = p["world_frame_id"], p["body_frame_id"]
        direction = np.radians(p["current_direction"])
        current = p["current_speed"] * np.array([np.cos(direction), np.sin(direction), 0.0])
        self.model = ShipModel(
            load_vessel(p["vessel_file"]),
            mass_uncertainty=p["mass_uncertainty"],
            force_uncertainty=p["force_uncertainty"],
            current_ned=current,
        )
        warm_up(self.model)  # the integrator's kernels, at start rather than at the first step
        self.x = make_state(p["initial_pose"], p["initial_velocity"])
        self.step = 0
        self.stepping_since: float | None = None  # monotonic time of step 0's odometry
        self.awaited_ns = -1  # lockstep: the stamp the plant is waiting for, -1 when not waiting
        self.extra_commands_seen = False  # a second actuator command in a step, once
        self.last_command_wall = -math.inf  # monotonic time the latest actuator command arrived

        self.rho = float(self.model.vessel["rho_water"])
        self.inputs = {
            name: InputChannel(name, topic, name in p["required_inputs"], np.zeros(6))
            for name, topic in INPUT_TOPICS.items()
            if name != "control" or p["control_input"] == "wrench"
        }
        self.actuators: ActuatorSet | None = None
        if p["control_input"] == "actuators":
            self._add_actuators(load_actuator_set(p["actuator_file"]), "control" in p["required_inputs"])
        self.required = [c for c in self.inputs.values() if c.required]
        # the executor's hand-over of an input marks that the readers have something: only then
        # does the lockstep's wait take from them itself (_step_inputs_ready)
        self._input_heard = False
        for channel in self.inputs.values():
            if channel.kind == "wrench":
                channel.handler = lambda msg, c=channel: self._on_wrench(c, msg)
                msg_type, raw = WrenchStamped, True
            else:
                channel.handler = lambda msg, c=channel: self._on_command(c, msg)
                msg_type, raw = Float64, False
            channel.subscription = self.create_subscription(
                msg_type, channel.topic, partial(self._heard, channel.handler), ALL_READER_QOS, raw=raw
            )
        self._graph_alarm = False  # _foreign_publishers saw what check_sole_publisher refuses
        self._next_graph_look = 0.0  # wall time (monotonic) of the lockstep's next look at the graph
        self.odom_pub = self.create_publisher(Odometry, ODOM_TOPIC, WRITER_QOS)
        # reliable with history, so a recorder gets every one; best-effort subscribers still match
        self.clock_pub = self.create_publisher(Clock, "/clock", WRITER_QOS) if p["publish_clock"] else None
        self._own_topics = [self.resolve_topic_name(ODOM_TOPIC)] + (["/clock"] if self.clock_pub else [])
        self._foreign_topic = ""  # the first of _own_topics another node was seen publishing
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", WRITER_QOS)
        self.diag_every = max(1, round(p["diagnostics_period"] * NS_PER_S / self.dt_ns))
        self.accepted_pub = self.create_publisher(Float64MultiArray, ACCEPTED_WRENCHES_TOPIC, WRITER_QOS)
        self._accepted: list[tuple[float, ...]] = []  # lockstep: rows not yet published (publish_accepted)
        template = Odometry()
        template.header.frame_id = self.world_frame_id
        template.child_frame_id = self.body_frame_id
        self.odom = OdometryEncoder(template)  # each step's odometry serialized in place

    def _declare_parameters(self) -> dict:
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        return {
            "vessel_file": d("vessel_file", "", "vessel parameter file; empty: the packaged catamaran"),
            "control_input": d(
                "control_input",
                "wrench",
                "wrench: the ideal 6-DOF force on control/wrench (the paper); actuators: one "
                "std_msgs/Float64 per thrust and angle of actuator_file's set (VRX's thrusters/<name>/...)",
                choices=CONTROL_INPUTS,
            ),
            "actuator_file": d(
                "actuator_file",
                "",
                "control_input actuators: the actuator set; empty: the catamaran's",
            ),
            "dt": d("dt", 0.01, "integration step and publishing period, s", 1e-4, 1.0),
            "control_period": d(
                "control_period",
                0.0,
                "lockstep: the control is awaited every control_period s (a multiple of dt) and held "
                "between (zero-order hold); 0: every step",
                0.0,
                100.0,
            ),
            "substeps": d("substeps", 1, "RK4 sub-steps per step (wrench held over all)", 1, 1000),
            "duration": d("duration", 0.0, "simulated time to run, s; 0 runs until shut down", 0.0, 1e7),
            "time_mode": d("time_mode", "lockstep", "lockstep or realtime", choices=("lockstep", "realtime")),
            "required_inputs": d(
                "required_inputs",
                ["control", "disturbance"],
                "lockstep: inputs waited for each step, a subset of [control, disturbance]",
            ),
            "input_timeout": d(
                "input_timeout", 2.0, "lockstep: wall time to wait for an input, s", 1e-3, 3600.0
            ),
            "startup_timeout": d(
                "startup_timeout", 30.0, "wall time to wait for the graph to connect, s", 0.0, 3600.0
            ),
            # a DDS reader and writer match independently: a client's wrench writer may learn
            # of the plant's reader a moment after the plant learnt of the writer, and what it
            # publishes before is lost to the plant's volatile reader.  The project's own
            # clients wait for that match themselves (ship_graph.odometry.OdometryAnswerer), so
            # ship-sim run sets 0 when every client is one of them; the default covers any
            # other ROS 2 client.
            "graph_settle": d(
                "graph_settle",
                0.2,
                "lockstep: wall time waited, once every client is matched, before step 0, s",
                0.0,
                60.0,
            ),
            "timeout_policy": d(
                "timeout_policy",
                "hold",
                "lockstep, input missing after input_timeout: hold the last wrench, use zero, or stop",
                choices=TIMEOUT_POLICIES,
            ),
            "staleness_limit": d(
                "staleness_limit",
                0.5,
                "realtime: a wrench older than this (wall s) is replaced by zero",
                1e-3,
                60.0,
            ),
            "max_abs_wrench": d(
                "max_abs_wrench", 1e8, "reject wrenches with a component beyond this, N or N m", 1.0, 1e15
            ),
            "observers": d(
                "observers",
                0,
                "nodes that hear odom without answering (a recorder): waited for at start",
                0,
                100,
            ),
            "mass_uncertainty": d(
                "mass_uncertainty", 0.0, "deltaM as a fraction of M (paper: 0.2)", -0.9, 10.0
            ),
            "force_uncertainty": d(
                "force_uncertainty",
                0.0,
                "deltaQ as a fraction of the model forces Q (paper: 0.3)",
                -1.0,
                10.0,
            ),
            "current_speed": d("current_speed", 0.0, "water current speed over ground, m/s", 0.0, 20.0),
            "current_direction": d(
                "current_direction",
                0.0,
                "direction the current flows towards, deg from north, clockwise",
                -360.0,
                360.0,
            ),
            "initial_pose": d(
                "initial_pose", [3.095, 9.0, 0.0, 0.0, 0.0, 0.0], "[x y z m, phi theta psi rad] in NED"
            ),
            "initial_velocity": d(
                "initial_velocity", [0.0] * 6, "[u v w m/s, p q r rad/s] in the body frame"
            ),
            "world_frame_id": d("world_frame_id", WORLD_FRAME_ID, "frame of the pose (NED)"),
            "body_frame_id": d("body_frame_id", BODY_FRAME_ID, "frame of twist and wrenches (FRD)"),
            "extra_input_publishers": d(
                "extra_input_publishers",
                "stop",
                "a second publisher matched on a required input: stop the run (exit 8) or warn and "
                "take the first wrench of each step (a restarted client while the dead one's lease runs)",
                choices=("stop", "warn"),
            ),
            "publish_clock": d(
                "publish_clock",
                True,
                "publish /clock; one plant per domain may: false for the other ships of a shared graph",
            ),
            "diagnostics_period": d("diagnostics_period", 1.0, "simulated s between /diagnostics", 1e-3, 1e6),
            "max_missing_steps": d(
                "max_missing_steps",
                5,
                "lockstep: end the run (exit 7) after this many consecutive steps without a required "
                "input; 0: never",
                0,
                1_000_000,
            ),
        } | {
            f"state_limits.{name}": d(
                f"state_limits.{name}", default, f"end the run beyond this {quantity}, {unit}", 1e-6, 1e12
            )
            for name, (default, quantity, unit) in STATE_LIMITS.items()
        }

    @staticmethod
    def _validate(p: dict) -> None:
        """Checks a parameter descriptor cannot express."""
        for name in ("initial_pose", "initial_velocity"):
            if len(p[name]) != 6:
                raise ValueError(f"parameter '{name}': needs 6 numbers, got {len(p[name])}")
            if not all(math.isfinite(v) for v in p[name]):
                raise ValueError(f"parameter '{name}': {list(p[name])} is not finite (NaN or Inf)")
        period, dt = p["control_period"], p["dt"]
        if period and (period < dt or abs(round(period / dt) * dt - period) > 1e-9 * period):
            raise ValueError(f"parameter 'control_period': {period} s is not a whole number of dt = {dt} s")
        if period and round(period / dt) > 1 and p["control_input"] != "wrench":
            raise ValueError(
                "parameter 'control_period': a control held over steps needs control_input 'wrench'"
            )
        unknown = set(p["required_inputs"]) - set(INPUT_TOPICS)
        if unknown:
            raise ValueError(f"parameter 'required_inputs': unknown input(s) {sorted(unknown)}")

    # --- inputs ---------------------------------------------------------------------------
    def _on_wrench(self, channel: InputChannel, data: bytes) -> None:
        """Accept the first valid wrench of the awaited step; count and (throttled) log the rest.

        Cheap on the reject path, so a flood of bad wrenches costs no good input: the wrench
        arrives serialized and is read in place (parse_wrench_stamped), never deserialized.
        """
        msg = parse_wrench_stamped(data)
        if msg is None:
            self._reject(channel, "malformed", "not a serialized geometry_msgs/WrenchStamped")
            return
        stamp_ns = msg.stamp_ns
        if self.mode == "lockstep" and stamp_ns == channel.stamp_ns:  # the step already has its wrench
            self._duplicate(channel, stamp_ns)
            return
        if self.mode == "lockstep" and channel.name == "control" and not self._control_step():
            self._reject(
                channel, "instant", f"t = {stamp_ns * 1e-9:.3f} s is not a control instant (control_period)"
            )
            return
        if self.mode == "lockstep" and stamp_ns != self.awaited_ns:
            self._reject(
                channel,
                "stamp",
                f"stamp {msg.sec}.{msg.nanosec:09d} s is not the awaited step {self.awaited_ns * 1e-9:.9f} s",
            )
            return
        values = msg.values
        reason = wrench_values_rejection(msg.frame_id, values, self.body_frame_id, self.max_abs_wrench)
        if reason is not None:
            self._reject(channel, reason.split(" ", 1)[0], reason)
            return
        channel.value = values
        channel.stamp_ns = stamp_ns
        channel.received_wall = time.monotonic()
        channel.accepted += 1
        if self.mode == "lockstep":
            self._accepted.append((stamp_ns / NS_PER_S, ACCEPTED_INPUTS.index(channel.name), *values))

    def _add_actuators(self, actuators: ActuatorSet, required: bool) -> None:
        """One command input per actuator channel; publishers of what the actuators deliver."""
        self.actuators = actuators
        self.delivered = actuators.initial()
        self._command_specs = {}
        for channel, rest in zip(actuators.channels, self.delivered, strict=True):
            name = f"{channel.actuator}_{channel.quantity}"
            self._command_specs[name] = channel
            self.inputs[name] = InputChannel(name, channel.topic, required, np.array([rest]))
        self.actuator_state_pub = self.create_publisher(JointState, ACTUATOR_STATE_TOPIC, WRITER_QOS)
        self.actuator_wrench_pub = self.create_publisher(WrenchStamped, ACTUATOR_WRENCH_TOPIC, WRITER_QOS)
        self.actuator_state = JointState()
        self.actuator_state.name = [a.name for a in actuators.actuators]

    def _on_command(self, channel: InputChannel, msg: Float64) -> None:
        """An actuator command (std_msgs/Float64: no stamp).  Lockstep: the first valid command
        on a topic after the plant published step k's odometry is step k's; later ones in the
        same step are duplicates.  Real time: the latest is applied."""
        self.last_command_wall = time.monotonic()
        if self.mode == "lockstep" and self.awaited_ns < 0:
            self._reject(
                channel, "unawaited", "no step is waiting for a command (before step 0 or after the end)"
            )
            return
        if self.mode == "lockstep" and channel.stamp_ns == self.awaited_ns:
            self._duplicate(channel, self.awaited_ns)
            return
        value = msg.data
        if not math.isfinite(value):
            self._reject(channel, "non-finite", f"command {value!r} is not finite")
            return
        command = self._command_specs[channel.name]
        if not command.minimum <= value <= command.maximum:
            channel.clipped += 1
        channel.value = np.array([value])
        channel.stamp_ns = self.awaited_ns if self.mode == "lockstep" else self.t_ns()
        channel.received_wall = time.monotonic()
        channel.accepted += 1

    def _take_earlier_commands(self, limit_s: float = 1.0) -> None:
        """Lockstep, just before step k's odometry is published: take every actuator command
        already in the plant's readers (at most limit_s of them).

        None of them can answer step k: a std_msgs/Float64 has no stamp, and what reached the
        plant before step k's odometry was sent before it.  A second command of step k-1 is a
        counted duplicate; one for a step that went on without it (input_timeout) is rejected
        as late; one before step 0 as unawaited.  Left to the executor, the first of them was
        taken as step k's command (a client sending two per step: the second applied in 39 of
        40 steps).  A command that reaches the plant after step k's odometry is step k's.
        """
        if self.actuators is None:
            return
        previous_ns = self.t_ns() - self.dt_ns if self.step > 0 else -1
        deadline = time.monotonic() + limit_s
        for channel in self.inputs.values():
            sub = channel.subscription
            while channel.kind == "command" and time.monotonic() < deadline:
                with sub.handle:
                    if sub.handle.take_message(sub.msg_type, sub.raw) is None:
                        break
                if previous_ns < 0:
                    self._reject(channel, "unawaited", "sent before step 0's odometry")
                elif channel.stamp_ns == previous_ns:
                    self._duplicate(channel, previous_ns)
                else:
                    self._reject(
                        channel,
                        "late",
                        f"arrived after step t = {previous_ns * 1e-9:.3f} s went on without it "
                        f"(input_timeout = {self.input_timeout} s), before the next odometry",
                    )

    def _duplicate(self, channel: InputChannel, stamp_ns: int) -> None:
        channel.duplicates += 1
        self.extra_commands_seen = self.extra_commands_seen or channel.kind == "command"
        self.logs.warning(
            f"{channel.name}:duplicate",
            self.t_ns(),
            f"second {channel.kind} for step t = {stamp_ns * 1e-9:.3f} s on "
            f"{self.resolve_topic_name(channel.topic)}: the first one is applied",
        )

    def _reject(self, channel: InputChannel, kind: str, reason: str) -> None:
        channel.last_rejection = reason
        channel.rejected += 1
        channel.rejected_by_reason[kind] = channel.rejected_by_reason.get(kind, 0) + 1
        self.logs.warning(
            f"{channel.name}:{kind}",
            self.t_ns(),
            f"rejected {channel.kind} on {self.resolve_topic_name(channel.topic)}: {reason}",
        )

    def _control_force(self) -> np.ndarray:
        """The control's generalised force over the coming step.

        Actuators: each responds to its command over the step (lag, rate limit, bounds:
        ActuatorSet.respond), and their forces at the start-of-step velocity through the
        water are held over the step, as a wrench is."""
        if self.actuators is None:
            return self.inputs["control"].value
        commands = np.array(
            [self.inputs[f"{c.actuator}_{c.quantity}"].value[0] for c in self.actuators.channels]
        )
        self.delivered = self.actuators.respond(self.delivered, commands, self.dt_ns / NS_PER_S)
        R = quaternion_to_rotation(self.x[3:7])
        nu_r = self.x[7:].copy()
        nu_r[:3] -= R.T @ self.model.current_ned  # the flow the rudders and fins see
        tau = self.actuators.generalised_force(self.delivered, nu_r, self.rho)
        self._publish_actuators(tau)
        return tau

    def _publish_actuators(self, tau: np.ndarray) -> None:
        """What the actuators deliver over step k, stamped t_k: angle (rad) as position, thrust
        (N) as effort, one joint per actuator; and their generalised force."""
        stamp = ns_to_stamp(self.t_ns())
        angle = {a.name: 0.0 for a in self.actuators.actuators}
        thrust = dict(angle)
        for c, value in zip(self.actuators.channels, self.delivered, strict=True):
            (angle if c.quantity == "angle" else thrust)[c.actuator] = float(value)
        msg = self.actuator_state
        msg.header.stamp = stamp
        msg.position = [angle[n] for n in msg.name]
        msg.effort = [thrust[n] for n in msg.name]
        self.actuator_state_pub.publish(msg)
        self.actuator_wrench_pub.publish(make_wrench(tau, stamp, self.body_frame_id))

    # --- outputs --------------------------------------------------------------------------
    def t_ns(self) -> int:
        return self.step * self.dt_ns

    def publish_state(self) -> None:
        t_ns = self.t_ns()
        if self.stepping_since is None:
            self.stepping_since = time.monotonic()
        self.odom_pub.publish(self.odom.encode(t_ns, self.x))
        if self.clock_pub is not None:
            self.clock_pub.publish(encode_clock(t_ns))
        if self.step % self.diag_every == 0 and not self.finished():  # the last one: final_diagnostics
            self.publish_diagnostics()
            self.publish_accepted()

    def publish_accepted(self) -> None:
        """The wrenches accepted since the last call, a row each (ship_graph.topics
        ACCEPTED_WRENCH_LABELS), in one message: a publish per diagnostics period, not per step."""
        if not self._accepted:
            return
        # by stamp, then input: a step's control and disturbance arrive in either order
        rows, self._accepted = sorted(self._accepted, key=lambda row: row[:2]), []
        labels, columns = ",".join(ACCEPTED_WRENCH_LABELS), len(ACCEPTED_WRENCH_LABELS)
        msg = Float64MultiArray()
        msg.layout.dim = [
            MultiArrayDimension(label=labels, size=len(rows), stride=len(rows) * columns),
            MultiArrayDimension(label="column", size=columns, stride=columns),
        ]
        msg.data = [value for row in rows for value in row]
        self.accepted_pub.publish(msg)

    def publish_diagnostics(self, final: tuple[int, str] | None = None) -> None:
        """The counts so far; final = (exit code, why) for the one message at the end of a run."""
        status = DiagnosticStatus(
            name=f"{self.get_fully_qualified_name()}: simulation", hardware_id="ship_plant"
        )
        counts = {"steps": self.step, "sim_time_s": self.t_ns() / NS_PER_S}
        for c in self.inputs.values():
            counts |= {f"{c.name}_accepted": c.accepted, f"{c.name}_missing": c.missing}
            counts |= {f"{c.name}_stale": c.stale, f"{c.name}_rejected": c.rejected}
            counts |= {f"{c.name}_duplicates": c.duplicates}
            if c.kind == "command":
                counts |= {f"{c.name}_clipped": c.clipped}
            counts |= {f"{c.name}_publishers": c.subscription.get_publisher_count()}
            counts |= {f"{c.name}_rejected_{k}": n for k, n in sorted(c.rejected_by_reason.items())}
        problems = sum(c.missing + c.stale + c.rejected + c.duplicates for c in self.inputs.values())
        status.level = DiagnosticStatus.WARN if problems else DiagnosticStatus.OK
        status.message = f"{problems} missing, stale, rejected or duplicate inputs" if problems else "ok"
        if final is not None:
            code, why = final
            counts |= {"exit_code": code, "result": why}
            if self.stepping_since is not None:  # the run's real-time factor: simulated over this
                counts |= {"stepping_wall_s": f"{time.monotonic() - self.stepping_since:.6f}"}
            status.level = DiagnosticStatus.OK if code == 0 else DiagnosticStatus.ERROR
            status.message = why if code else f"finished: {status.message}"
        status.values = [KeyValue(key=k, value=str(v)) for k, v in counts.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = ns_to_stamp(self.t_ns())
        self.diag_pub.publish(msg)

    def integrate(self) -> None:
        x = rk4_step(
            self.model.state_derivative,
            self.x,
            self._control_force() + self.inputs["disturbance"].value,
            self.dt_ns / NS_PER_S,
            self.substeps,
        )
        self.check_state(x)  # before x becomes the state: nothing beyond the limits is published
        self.x = x
        self.step += 1

    def check_state(self, x: np.ndarray) -> None:
        """Raise RunEndedError (exit 6) if x is not finite or beyond a state limit."""
        fault = beyond_limits(x, self.limits)
        if fault is None:
            return
        name, value = fault
        if name == "finite":
            raise RunEndedError(6, f"the state after step {self.step} is not finite: {np.array2string(x)}")
        _, quantity, unit = STATE_LIMITS[name]
        raise RunEndedError(
            6,
            f"{name} {quantity} = {value:.4g} {unit} after step {self.step} is beyond "
            f"state_limits.{name} = {self.limits[name]:g} {unit}",
        )

    def _foreign_publishers(self) -> bool:
        """A cheap look (2-3 us a topic) for what check_sole_publisher would refuse.

        Sticky: a foreign odometry or /clock publisher once seen is refused even if it left
        (two plants started together see each other; the faster one must not leave the
        other to run on as if alone)."""
        for topic in self._own_topics:
            if publishers_on_graph(self, topic) > 1:
                self._foreign_topic = self._foreign_topic or topic
                return True
        return self.extra_input_publishers == "stop" and any(
            c.subscription.get_publisher_count() > 1 for c in self.required
        )

    def check_sole_publisher(self) -> None:
        """Raise RunEndedError (exit 8) if a node other than this plant publishes odometry or /clock,
        or (extra_input_publishers 'stop') a second node publishes a required input."""
        for c in self.required:
            if c.subscription.get_publisher_count() > 1 and self.extra_input_publishers == "warn":
                self.logs.warning(
                    f"{c.name}:publishers",
                    self.t_ns(),
                    f"{c.subscription.get_publisher_count()} publishers of "
                    f"{self.resolve_topic_name(c.topic)}: the first valid wrench of each step is applied, "
                    "whoever sent it",
                )
        if self.extra_input_publishers == "stop":
            for c in self.required:
                if c.subscription.get_publisher_count() > 1:
                    topic = self.resolve_topic_name(c.topic)
                    names = self._publisher_names(topic)
                    raise RunEndedError(
                        8,
                        f"{c.subscription.get_publisher_count()} publishers of {topic} ({', '.join(names)}): "
                        "one per input, or a stranger could steer the ship (extra_input_publishers = stop)",
                    )
        self._foreign_publishers()
        for topic in self._own_topics:
            if topic == self._foreign_topic:  # the names only when it fails
                names = self._publisher_names(topic)
                if self.get_fully_qualified_name() in names:
                    names.remove(self.get_fully_qualified_name())  # this plant, once
                others = names or ["a node that has left already"]
                raise RunEndedError(
                    8,
                    f"another publisher of {topic} on ROS_DOMAIN_ID "
                    f"{self.context.get_domain_id()}: {', '.join(others) or 'a node without a name'}; "
                    "the plant must be the only one (two runs on one domain?)",
                )

    def _publisher_names(self, topic: str) -> list[str]:
        """The publishers of topic by node name, sorted; only when the run fails for them."""
        for _ in range(20):  # discovery may not know a stranger's name yet: up to 1 s
            if not any("_UNKNOWN_" in i.node_name for i in self.get_publishers_info_by_topic(topic)):
                break
            time.sleep(0.05)
        return sorted(
            f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in self.get_publishers_info_by_topic(topic)
        )

    def finished(self) -> bool:
        return self.duration_ns > 0 and self.t_ns() >= self.duration_ns

    # --- lockstep -------------------------------------------------------------------------
    def wait_for_graph(self, executor) -> bool:
        """Wait until each required input is matched with a client that also hears odom.

        Matched means the DDS endpoints are connected, not only that the graph lists
        them.  odom must be matched with every client node and with the observers.
        """
        odom_topic = self.resolve_topic_name(ODOM_TOPIC)

        def unconnected() -> list[str]:
            listeners = {
                (i.node_namespace, i.node_name) for i in self.get_subscriptions_info_by_topic(odom_topic)
            }
            hear_odom = set(listeners)
            # a controller on the estimate (state_topic odometry/filtered) hears the plant through it
            estimate_topic = self.resolve_topic_name(FILTERED_ODOM_TOPIC)
            listeners |= {
                (i.node_namespace, i.node_name) for i in self.get_subscriptions_info_by_topic(estimate_topic)
            }
            clients: set[tuple[str, str]] = set()
            missing = []
            for c in self.required:
                topic = self.resolve_topic_name(c.topic)
                talkers = {(i.node_namespace, i.node_name) for i in self.get_publishers_info_by_topic(topic)}
                clients |= talkers & listeners  # a node that only publishes (ros2 topic pub) is no client
                if not talkers & listeners:
                    missing.append(f"no node publishes {topic} and subscribes {odom_topic}")
                elif c.subscription.get_publisher_count() == 0:
                    # DDS matches no writer of another type either: say so, not a QoS guess
                    expected = message_type_name(c.subscription.msg_type)
                    wrong = sorted(
                        (f"{i.node_namespace.rstrip('/')}/{i.node_name}", i.topic_type)
                        for i in self.get_publishers_info_by_topic(topic)
                        if i.topic_type != expected
                    )
                    if wrong:
                        as_types = "; ".join(f"{name} publish(es) {topic} as {kind}" for name, kind in wrong)
                        missing.append(f"{as_types}: type mismatch: the plant takes {expected}")
                        continue
                    names = ", ".join(sorted(f"{ns.rstrip('/')}/{n}" for ns, n in talkers))
                    missing.append(
                        f"{names} publish(es) {topic} but none matched the plant's reliable reader: "
                        "a best-effort publisher? (incompatible QoS, see the plant's log)"
                    )
            wanted = len(clients & hear_odom) + self.observers
            if self.odom_pub.get_subscription_count() < wanted:
                missing.append(
                    f"{self.odom_pub.get_subscription_count()} of {wanted} subscribers on {odom_topic}"
                )
            return missing

        if spin_until(
            executor, lambda: self._foreign_publishers() or not unconnected(), self.startup_timeout
        ):
            self.check_sole_publisher()  # a second plant on this domain is refused before step 0
            if self.graph_settle > 0:
                settle = time.monotonic() + self.graph_settle
                spin_until(executor, lambda: time.monotonic() >= settle, self.graph_settle + 1.0)
                self.check_sole_publisher()
            return not SHUTDOWN.is_set()
        if SHUTDOWN.is_set():
            self.get_logger().info("shut down while waiting for the graph to connect")
            return False
        why = "; ".join(unconnected())
        self.get_logger().error(
            f"graph not connected after startup_timeout = {self.startup_timeout} s: {why}"
        )
        return False

    def run_lockstep(self, executor) -> None:
        while not SHUTDOWN.is_set():
            self._take_earlier_commands()
            self.awaited_ns = self.t_ns()  # foreign publishers: checked at the end of each wait below
            self.publish_state()
            if self.finished():
                break
            timeout = self.startup_timeout if self.step == 0 else self.input_timeout
            # a foreign publisher ends the wait within GRAPH_LOOK_S, not after input_timeout
            spin_until(executor, self._step_inputs_ready, timeout)
            if self._graph_alarm or self._graph_look_due():
                self.check_sole_publisher()
            if SHUTDOWN.is_set():
                break
            late = [c for c in self._awaited() if c.stamp_ns != self.awaited_ns]
            for c in late:
                c.missing += 1
                self.get_logger().warning(
                    f"step {self.step} (t = {self.awaited_ns / NS_PER_S:.3f} s): no {c.kind} on "
                    f"{self.resolve_topic_name(c.topic)} within {timeout} s, policy '{self.timeout_policy}'"
                )
                if self.timeout_policy == "zero":
                    c.value = np.zeros_like(c.value)
            if late and self.timeout_policy == "stop":
                raise RunEndedError(4, f"no input on {', '.join(c.name for c in late)} within {timeout} s")
            self.consecutive_missing = self.consecutive_missing + 1 if late else 0
            if self.max_missing_steps and self.consecutive_missing >= self.max_missing_steps:
                rejected = "; ".join(
                    f"the last {c.kind} rejected on {self.resolve_topic_name(c.topic)}: {c.last_rejection}"
                    for c in late
                    if c.last_rejection
                )
                raise RunEndedError(
                    7,
                    f"{self.consecutive_missing} consecutive steps without an accepted "
                    f"{'wrench' if all(c.kind == 'wrench' for c in late) else 'input'} on "
                    f"{', '.join(self.resolve_topic_name(c.topic) for c in late)} "
                    f"(max_missing_steps = {self.max_missing_steps}, input_timeout = {self.input_timeout} s)"
                    + (f"; {rejected}" if rejected else ""),
                )
            if self.extra_commands_seen and not late:
                self._wait_for_trailing_commands(executor)
            self.awaited_ns = -1
            self.integrate()

    def _wait_for_trailing_commands(self, executor) -> None:
        """Once a client was seen sending a second command in a step: before stepping, wait
        (blocked, at most COMMAND_GRACE_MAX_S) until COMMAND_GRACE_S passes without a command.

        A command cannot answer the next odometry before it is published, so each one that
        comes now is a counted duplicate of this step.  Blocked, not polling: waking for the
        client's first command the plant may have taken the CPU the client needs to send its
        second (measured: the second landed after the next odometry in 0-23 of 40 steps).
        """
        end = time.monotonic() + COMMAND_GRACE_MAX_S
        spin_until(
            executor,
            lambda: time.monotonic() - self.last_command_wall >= COMMAND_GRACE_S or time.monotonic() >= end,
            COMMAND_GRACE_MAX_S + 0.01,
            poll_s=COMMAND_GRACE_S,
        )

    def _heard(self, handler, msg) -> None:
        self._input_heard = True
        handler(msg)

    def _step_inputs_ready(self) -> bool:
        """The lockstep wait's condition: the step's inputs all arrived, or a foreign publisher
        is on the graph (looked at every GRAPH_LOOK_S).

        In a composed process the executor hands over the controller's and the disturbance
        node's messages too, and this runs after each: taking from the plant's own readers
        (2 takes) and asking the graph (2-4 counts) at every one of them cost a quarter of
        that process's time (py-spy), so the readers are taken only once the executor handed
        over an input of the plant's."""
        if self._input_heard:
            self._input_heard = False
            self._take_inputs()
        if self._all_inputs_arrived():
            return True
        if self._graph_look_due() and self._foreign_publishers():
            self._graph_alarm = True
            return True
        return False

    def _graph_look_due(self) -> bool:
        now = time.monotonic()
        if now < self._next_graph_look:
            return False
        self._next_graph_look = now + GRAPH_LOOK_S
        return True

    def _take_inputs(self, limit_s: float = 0.05) -> None:
        """Take what is queued in the input readers, each message handled as the executor would.

        The executor hands over one message per spin_once, and its round costs about 250 us,
        ten times the plant's handling of a wrench it refuses: a flood of 12,000 wrenches
        stalled the steps for 5-10 s.  Once a message was taken here, the readers are polled
        until BURST_QUIET_S passes without one (a flood's next is 60-80 us behind), until the
        step has all it waits for, or until limit_s (the wait's own deadline is then checked
        again).  Nothing queued: back to the executor at once.
        """
        deadline = time.monotonic() + limit_s
        quiet_until = None
        while not self._all_inputs_arrived() and time.monotonic() < deadline:
            taken = 0
            for channel in self.inputs.values():
                sub = channel.subscription
                while not self._all_inputs_arrived() and time.monotonic() < deadline:
                    with sub.handle:
                        message = sub.handle.take_message(sub.msg_type, sub.raw)
                    if message is None:
                        break
                    taken += 1
                    channel.handler(message[0])
            now = time.monotonic()
            if taken:
                quiet_until = now + BURST_QUIET_S
            elif quiet_until is None or now >= quiet_until:
                break

    def _all_inputs_arrived(self) -> bool:
        return all(c.stamp_ns == self.awaited_ns for c in self._awaited())

    def _control_step(self) -> bool:
        """Lockstep: whether the control is awaited at this step (every control_every steps)."""
        return self.step % self.control_every == 0

    def _awaited(self) -> list[InputChannel]:
        """The required inputs of this step: the control only at control instants (held between)."""
        if self.control_every == 1 or self._control_step():
            return self.required
        return [c for c in self.required if c.name != "control"]

    # --- real time ------------------------------------------------------------------------
    def run_realtime(self, executor) -> None:
        dt = self.dt_ns / NS_PER_S
        next_tick = time.monotonic()
        while not SHUTDOWN.is_set():
            self.check_sole_publisher()
            self.publish_state()
            if self.finished():
                break
            next_tick += dt
            spin_until(executor, lambda: False, max(0.0, next_tick - time.monotonic()))
            now = time.monotonic()
            for c in self.inputs.values():
                if c.accepted and now - c.received_wall > self.staleness_limit and c.value.any():
                    c.stale += 1
                    c.value = np.zeros_like(c.value)
                    self.get_logger().warning(
                        f"{c.kind} on {self.resolve_topic_name(c.topic)} older than "
                        f"staleness_limit = {self.staleness_limit} s: using zero"
                    )
            self.integrate()


def run_simulation(node: PlantNode, executor) -> int:
    """The plant's own loop; its exit code, one of PLANT_EXIT_REASONS."""
    code, why = 0, PLANT_EXIT_REASONS[0]
    try:
        if node.wait_for_graph(executor):  # both modes start once the clients are connected
            if node.mode == "realtime":
                node.run_realtime(executor)
            else:
                node.run_lockstep(executor)
        elif not SHUTDOWN.is_set():
            code, why = 3, PLANT_EXIT_REASONS[3]
    except RunEndedError as ended:
        code, why = ended.code, str(ended)
    if code == 0 and SHUTDOWN.is_set() and not node.finished() and node.duration_ns > 0:
        code, why = 5, f"interrupted by {SHUTDOWN_SIGNAL.get('name', 'a signal')} before its duration"
    node.publish_accepted()
    node.publish_diagnostics(final=(code, why))
    t, duration = node.t_ns() / NS_PER_S, node.duration_ns / NS_PER_S
    if code:
        node.get_logger().error(f"stopped at t = {t:.3f} s of {duration:g} s: {why}")
    else:
        node.get_logger().info(f"finished at t = {t:.3f} s after {node.step} steps")
    return code


def main() -> None:
    run_node(PlantNode, "plant", run_simulation)


if __name__ == "__main__":
    main()
