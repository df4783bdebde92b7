"""What the nodes of the graph agree on: topic names, QoS, frames, stamps, message <-> numpy.

Topic names are relative, so the node namespace (default /ship, change it with
`--ros-args -r __ns:=/other`) puts a second ship in the same graph.
"""

from __future__ import annotations

import contextlib
import faulthandler
import math
import os
import signal
import struct
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.duration import Duration
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from .kinematics import Array

DEFAULT_NAMESPACE = "/ship"
ODOM_TOPIC = "odom"
CONTROL_WRENCH_TOPIC = "control/wrench"
DISTURBANCE_WRENCH_TOPIC = "disturbance/wrench"
WORLD_FRAME_ID = "world_ned"  # REP-103 suffix: x north, y east, z down
BODY_FRAME_ID = "base_link_frd"  # x forward, y starboard, z down

# QoS contract of the graph (README, "QoS").  All reliable.
#
# Writers keep a deep history and offer it to late readers (transient local).  A
# transient-local writer matches readers of either durability, so any ROS 2 client
# (default QoS: reliable, volatile, keep-last 10) hears the graph, and a recorder that
# asks for transient local gets what was published before it matched.
WRITER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10_000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# Readers are volatile: a reader that asks for transient local refuses every volatile
# writer (DDS's request-offered rule), which is the default of rclpy, rclcpp and `ros2
# topic pub`.  Nothing is lost by it in lockstep: the plant publishes step 0 only once
# every client's odometry reader and wrench writer are matched (`wait_for_graph`), and
# the project's clients answer only once their wrench writer is matched with the plant.
# The plant's inputs read keep-all: every wrench is seen, none dropped by a burst.
ALL_READER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
# Readers that answer the newest state only: the clients' odom.  In lockstep one odom is
# outstanding at a time.
LATEST_READER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# The plant's exit codes, and what the runner says about each.  A run is OK only with 0:
# the plant reached its duration (or, with duration 0, was shut down).
PLANT_EXIT_REASONS = {
    0: "reached its duration",
    2: "a bad parameter, file or expression at start",
    3: "the graph did not connect within startup_timeout",
    4: "an input timed out under timeout_policy 'stop'",
    5: "interrupted (SIGINT/SIGTERM/SIGHUP) before its duration",
    6: "the ship's state left its physical bounds (non-finite or beyond the limits)",
    7: "too many consecutive steps without a required input (max_missing_steps)",
    8: "another publisher of its odometry or /clock, or a second one of a required input, on the domain",
}


def sole_publisher(subscription) -> bool:
    """True while exactly one publisher is matched with subscription.

    The plant is the only source of odometry and /clock in a run.  rclpy 7.1's message
    info carries no publisher GID (measured: source and received timestamps and sequence
    numbers only), so a message cannot be traced to its writer; what can be seen is how
    many writers are matched.  DDS delivers a writer's data only after matching it, so
    a second writer's message never arrives while this says True.
    """
    return subscription.get_publisher_count() == 1


NS_PER_S = 1_000_000_000


def stamp_to_ns(stamp: Time) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def ns_to_stamp(t_ns: int) -> Time:
    return Time(sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S)


def state_from_odometry(msg: Odometry) -> Array:
    """The plant's 13-state [position NED, quaternion w x y z, nu] from an Odometry message."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    return np.array([p.x, p.y, p.z, q.w, q.x, q.y, q.z, v.x, v.y, v.z, w.x, w.y, w.z])


def fill_odometry(msg: Odometry, x: Array) -> Odometry:
    """Write a 13-state into msg (pose in the world frame, twist in the body frame)."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    p.x, p.y, p.z = float(x[0]), float(x[1]), float(x[2])
    q.w, q.x, q.y, q.z = float(x[3]), float(x[4]), float(x[5]), float(x[6])
    v.x, v.y, v.z = float(x[7]), float(x[8]), float(x[9])
    w.x, w.y, w.z = float(x[10]), float(x[11]), float(x[12])
    return msg


def wrench_to_array(msg: WrenchStamped) -> Array:
    f, t = msg.wrench.force, msg.wrench.torque
    return np.array([f.x, f.y, f.z, t.x, t.y, t.z])


def make_wrench(tau: Array, stamp: Time, frame_id: str = BODY_FRAME_ID) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp.sec, stamp.nanosec  # a copy: never alias
    msg.header.frame_id = frame_id
    f, t = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z = float(tau[0]), float(tau[1]), float(tau[2])
    t.x, t.y, t.z = float(tau[3]), float(tau[4]), float(tau[5])
    return msg


def wrench_rejection(msg: WrenchStamped, values: Array, frame_id: str, max_abs: float) -> str | None:
    """Why a wrench (values = wrench_to_array(msg)) must not be applied, or None if it is good."""
    return wrench_values_rejection(msg.header.frame_id, values, frame_id, max_abs)


@dataclass(frozen=True)
class SerializedWrench:
    """What the plant reads of a serialized geometry_msgs/WrenchStamped (parse_wrench_stamped)."""

    sec: int
    nanosec: int
    frame_id: str
    values: Array  # (6,) force then torque

    @property
    def stamp_ns(self) -> int:
        return self.sec * NS_PER_S + self.nanosec


_CDR_ORDER = {b"\x00\x00": ">", b"\x00\x01": "<"}  # encapsulation kind: CDR big / little endian


def parse_wrench_stamped(data: bytes) -> SerializedWrench | None:
    """A serialized (CDR) geometry_msgs/WrenchStamped read without building the message, or None if
    it is not one.

    Deserializing a WrenchStamped into Python costs about 56 us, twice the plant's handling of
    it: a flood of wrenches it only counts and refuses was paid mostly in deserialization.
    Layout (XCDR1, aligned from the end of the 4-byte encapsulation header): int32 sec, uint32
    nanosec, frame_id (uint32 length with the NUL, bytes), 6 float64 at the next multiple of 8.
    """
    order = _CDR_ORDER.get(bytes(data[:2]))
    if order is None or len(data) < 16:
        return None
    sec, nanosec, length = struct.unpack_from(order + "iII", data, 4)
    end = 16 + length
    values_at = 4 + ((end - 4 + 7) & ~7)
    if length == 0 or values_at + 48 > len(data):
        return None
    frame_id = bytes(data[16 : end - 1]).decode("utf-8", errors="replace")
    values = np.frombuffer(data, dtype=order + "f8", count=6, offset=values_at).astype(float)
    return SerializedWrench(sec, nanosec, frame_id, values)


def wrench_values_rejection(frame: str, values: Array, frame_id: str, max_abs: float) -> str | None:
    """wrench_rejection of a wrench in frame with values."""
    if frame != frame_id:
        return f"frame_id '{frame}' is not '{frame_id}'"
    if not all(math.isfinite(v) for v in values):
        return "non-finite component (NaN or Inf)"
    if np.max(np.abs(values)) > max_abs:
        return f"component beyond max_abs_wrench = {max_abs:g}"
    return None


def spin_until(executor, done: Callable[[], bool], timeout_s: float, poll_s: float = 0.05) -> bool:
    """Spin until done(), timeout_s of wall time, or SHUTDOWN; True if done() became true.

    Every spin call has a timeout: executors can hang in a timeout-less spin.
    """
    deadline = time.monotonic() + timeout_s
    while not done():
        remaining = deadline - time.monotonic()
        if remaining <= 0 or SHUTDOWN.is_set():
            return False
        executor.spin_once(timeout_sec=min(remaining, poll_s))
    return True


def declare(
    node, name: str, default, description: str, low=None, high=None, choices=None, dynamic: bool = False
):
    """Declare a parameter with its description and range; return its value.

    A value out of range or of the wrong type raises here, at start-up, naming the
    parameter; choices are checked the same way for string parameters.  Parameters are
    read_only (a set while running is refused, naming it) unless dynamic: then the node
    applies a new value in its on-set callback (see on_set_parameters).
    """
    descriptor = ParameterDescriptor(description=description, read_only=not dynamic)
    if low is not None:
        if isinstance(default, float):
            descriptor.floating_point_range = [FloatingPointRange(from_value=low, to_value=high)]
        else:
            descriptor.integer_range = [IntegerRange(from_value=low, to_value=high)]
    if choices:
        descriptor.additional_constraints = f"one of {', '.join(choices)}"
    value = node.declare_parameter(name, default, descriptor).value
    if value is None and isinstance(default, list):
        value = []  # a YAML `[]` has no element type, so rcl leaves the parameter unset
    if choices and value not in choices:
        raise ValueError(f"parameter '{name}': '{value}' is not one of {', '.join(choices)}")
    return value


def on_set_parameters(node, apply: Callable[[dict[str, object]], str | None]) -> None:
    """Call apply({name: value}) for every accepted set of the node's dynamic parameters.

    rclpy has checked type, range and read_only before; apply returns None when the new
    values took effect, or the reason they cannot (the set is then refused, nothing
    applied).
    """

    def callback(parameters):
        reason = apply({p.name: p.value for p in parameters})
        if reason is None:
            node.get_logger().info(
                "parameters set: " + ", ".join(f"{p.name} = {p.value}" for p in parameters)
            )
        return SetParametersResult(successful=reason is None, reason=reason or "")

    node.add_on_set_parameters_callback(callback)


# Set by SIGINT, SIGTERM or SIGHUP in a node process: every loop of the node checks it.
SHUTDOWN = threading.Event()
SHUTDOWN_SIGNAL: dict[str, str] = {}  # {"name": "SIGTERM"} once a signal came
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def _on_stop_signal(signum, _frame) -> None:
    SHUTDOWN_SIGNAL.setdefault("name", signal.Signals(signum).name)
    SHUTDOWN.set()


# The largest forward jump of the odometry stamp a client accepts (simulated time): the plant
# steps by dt <= 1 s (its parameter range), and a slow client may miss a few steps in real time.
MAX_ODOMETRY_STEP_NS = 5 * NS_PER_S


class OdometryAnswerer:
    """A client's odometry input: answer(msg) runs for each odometry the plant publishes.

    Two rules of the graph live here, so every client keeps them:
    - Only the plant's odometry is answered: a message is refused while more than one
      publisher is matched on the topic (sole_publisher), with a throttled error naming them.
    - Stamps only move forward, by at most MAX_ODOMETRY_STEP_NS: a spoofer's odometry that
      arrives before DDS reports its writer matched is refused by its stamp.
    - The first answer waits until reply_publisher (the wrench the plant waits for) is
      matched with every subscriber the graph lists on its topic: a reply published
      before that is lost to the plant (DDS matches both ends independently).  The
      odometry that came too early is kept and answered once matched.
    Non-finite odometry is ignored with a warning; after SIGINT/SIGTERM/SIGHUP nothing
    more is answered.
    """

    def __init__(self, node, answer: Callable[[Odometry], None], reply_publisher, poll_s: float = 0.005):
        self.node, self.answer, self.reply_publisher = node, answer, reply_publisher
        self.ready = False
        self.pending: Odometry | None = None
        self.refused = 0
        self.last_stamp_ns: int | None = None
        self.subscription = node.create_subscription(Odometry, ODOM_TOPIC, self._on_odom, LATEST_READER_QOS)
        self._timer = node.create_timer(poll_s, self._answer_pending)

    def _matched(self) -> bool:
        matched = self.reply_publisher.get_subscription_count()
        listed = len(self.node.get_subscriptions_info_by_topic(self.reply_publisher.topic_name))
        # the plant creates its wrench readers before its odometry writer, so once its
        # odometry arrives here the graph lists them
        return matched >= listed

    def _answer_pending(self) -> None:
        if self.pending is None or SHUTDOWN.is_set() or not self._matched():
            return
        self.ready = True
        self._timer.cancel()
        msg, self.pending = self.pending, None
        self.answer(msg)

    def _on_odom(self, msg: Odometry) -> None:
        if SHUTDOWN.is_set():
            return
        # both views: the matched count and the graph (discovery), whichever learns first
        if (
            not sole_publisher(self.subscription)
            or self.node.count_publishers(self.subscription.topic_name) > 1
        ):
            self.refused += 1
            topic = self.subscription.topic_name
            names = sorted(
                f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                for i in self.node.get_publishers_info_by_topic(topic)
            )
            self.node.get_logger().error(
                f"odometry refused: {len(names)} publishers on {topic} ({', '.join(names)}); "
                "only the plant may publish it",
                throttle_duration_sec=1.0,
            )
            return
        if not all(math.isfinite(v) for v in state_from_odometry(msg)):
            self.node.get_logger().warning(
                f"odometry stamped {stamp_to_ns(msg.header.stamp)} ns is not finite: ignored",
                throttle_duration_sec=1.0,
            )
            return
        stamp = stamp_to_ns(msg.header.stamp)
        if self.last_stamp_ns is not None and not (
            self.last_stamp_ns < stamp <= self.last_stamp_ns + MAX_ODOMETRY_STEP_NS
        ):
            # DDS reports a new writer's match some 50-100 ms after its first data can
            # arrive (measured): the plant's stamps only move forward, by steps, so a
            # stranger's in that window is refused here.
            self.refused += 1
            self.node.get_logger().error(
                f"odometry refused: stamp {stamp * 1e-9:.3f} s after {self.last_stamp_ns * 1e-9:.3f} s is "
                "not the plant's next step",
                throttle_duration_sec=1.0,
            )
            return
        self.last_stamp_ns = stamp
        if self.ready:
            self.answer(msg)
        else:
            self.pending = msg
            self._answer_pending()


# The executor of every node process (README, "Executors"): measured per node with
# SHIP_SIM_EXECUTOR=single|events beside each other (bench/report.py).  Every spin call of
# the project has a timeout: EventsExecutor hangs in a timeout-less spin.
EXECUTORS = ("events", "single")
DEFAULT_EXECUTOR = "events"


def make_executor(kind: str | None = None, context=None, name: str | None = None):
    """The executor named by kind, or by SHIP_SIM_EXECUTOR_<NAME> (the node's, e.g.
    SHIP_SIM_EXECUTOR_PLANT), or by SHIP_SIM_EXECUTOR, or DEFAULT_EXECUTOR."""
    import os

    own = os.environ.get(f"SHIP_SIM_EXECUTOR_{name.upper()}") if name else None
    kind = kind or own or os.environ.get("SHIP_SIM_EXECUTOR") or DEFAULT_EXECUTOR
    if kind not in EXECUTORS:
        raise ValueError(f"SHIP_SIM_EXECUTOR={kind}: one of {', '.join(EXECUTORS)}")
    if kind == "single":
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor(context=context)
    return EventsExecutor(context=context)


def install_stop_signals() -> None:
    """SIGINT, SIGTERM and SIGHUP only set SHUTDOWN (rclpy's own handlers are off)."""
    for signum in STOP_SIGNALS:
        signal.signal(signum, _on_stop_signal)


def wait_for_acks(nodes, timeout_s: float = None) -> list[str]:
    """Wait until every publisher of nodes is acknowledged by its subscribers, one deadline for all.

    Returns the topics still unacknowledged at the deadline.
    """
    deadline = time.monotonic() + (ACK_TIMEOUT_S if timeout_s is None else timeout_s)
    return [
        p.topic_name
        for node in nodes
        for p in node.publishers
        if not p.wait_for_all_acked(Duration(seconds=max(0.0, deadline - time.monotonic())))
    ]


def run_node(
    make_node: Callable[[], object],
    name: str,
    body: Callable[[object, object], int] | None = None,
    drain_limit_s: float = 10.0,
) -> None:
    """The main() of every node of the graph: init, build, spin (or run body), shut down, exit.

    body(node, executor) returns the exit code; without it the node spins (with a
    timeout, always) until SIGINT, SIGTERM or SIGHUP.  rclpy's own signal handlers are
    off: a signal only sets SHUTDOWN, so the node ends in order: its loop returns, a
    spinning node handles what is still queued in its readers (drain: bounded by what is
    outstanding, at most drain_limit_s; clients answer nothing after the signal), every
    publisher waits until its subscribers acknowledged what it sent, and only then the
    node and the context go.  A bad parameter, file or expression raised while building
    the node is logged as fatal and exits with code 2.

    Every step of that teardown runs under a watchdog (Teardown): a step that overruns its
    limit (its own bound + TEARDOWN_GRACE_S) is logged by name and the process exits with
    the node's exit code, as it would have: a node cannot hang in its teardown, even in C
    with the GIL held.  By executor.shutdown, destroy_node and rclpy.try_shutdown what the
    node sent is acknowledged (or reported as not); they only release what os._exit releases.
    """
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    install_stop_signals()
    executor = make_executor(name=name)
    node = None
    exit_code = 0
    teardown = Teardown(name)
    try:
        node = make_node()
        executor.add_node(node)
        if body is not None:
            exit_code = body(node, executor)
        else:
            while not SHUTDOWN.is_set():
                executor.spin_once(timeout_sec=SPIN_POLL_S)
            with teardown.step("drain", drain_limit_s, exit_code):
                drain(executor, limit_s=drain_limit_s)
        with teardown.step("wait_for_acks", ACK_TIMEOUT_S, exit_code):
            unacked = wait_for_acks([node])
        if unacked:
            node.get_logger().warning(f"shutting down with unacknowledged messages on {', '.join(unacked)}")
    except Exception as exc:
        logger = node.get_logger() if node is not None else rclpy.logging.get_logger(name)
        logger.fatal(f"{type(exc).__name__}: {exc}")
        exit_code = 2
    finally:
        with teardown.step("executor.shutdown", 1.0, exit_code):
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            with teardown.step("destroy_node", 0.0, exit_code):
                node.destroy_node()
        with teardown.step("rclpy.try_shutdown", 0.0, exit_code):
            rclpy.try_shutdown()
    with teardown.step("exit", 0.0, exit_code):
        exit_now(exit_code)


# The grace of a teardown step beyond its own bound (drain_limit_s, ACK_TIMEOUT_S,
# executor.shutdown's 1 s); a step without a bound of its own gets it alone.  Measured (a
# disturbance node, 2 cores at load 8): executor.shutdown 0.2 ms, destroy_node 3-5 ms,
# rclpy.try_shutdown 0.2 ms.
TEARDOWN_GRACE_S = 2.0
# For tests (tests/test_teardown.py): SHIP_SIM_TEARDOWN_STALL=STEP makes that teardown step of
# run_node block for an hour before it runs; STEP:gil blocks in C holding the GIL, as a
# native hang does (EventsExecutor spins at 100 % CPU holding it).
TEARDOWN_STALL_ENV = "SHIP_SIM_TEARDOWN_STALL"


class Teardown:
    """The watchdog of a node process's teardown: each step has a limit; one that overruns ends it.

    A step overrunning its limit (its own bound limit_s + TEARDOWN_GRACE_S) is logged
    (`teardown step 'NAME' overran ...`) and the process exits with the code given for the
    step, without waiting for the step to return.  Three watchers, so that a step hung in C
    while holding the GIL still ends in bounded time:
    - a Python thread, at the deadline: logs the step by name, flushes, os._exit(code);
    - faulthandler (a C thread), 0.5 s later: dumps every thread's Python stack to stderr,
      which names the step (its line in run_node) and where it hangs;
    - a POSIX timer (timer_create, SIGEV_THREAD: glibc calls _exit(code) in a thread of its
      own), 1 s after the deadline: the exit, with the code, without the GIL.
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self._changed = threading.Condition()
        self._step: tuple[str, float, float, int] | None = None  # (name, limit, deadline, code)
        self._stall = os.environ.get(TEARDOWN_STALL_ENV, "")
        self._thread: threading.Thread | None = None

    @contextlib.contextmanager
    def step(self, step: str, limit_s: float, code: int):
        limit = limit_s + TEARDOWN_GRACE_S
        if self._thread is None:
            self._thread = threading.Thread(target=self._watch, name="teardown-watchdog", daemon=True)
            self._thread.start()
        with self._changed:
            self._step = (step, limit, time.monotonic() + limit, code)
            self._changed.notify()
        faulthandler.dump_traceback_later(limit + 0.5, exit=False)
        native = _NativeExitTimer.start(code, limit + 1.0)
        try:
            if self._stall.split(":")[0] == step:
                _stall(hold_gil=self._stall.endswith(":gil"))
            yield
        finally:
            if native is not None:
                native.cancel()
            faulthandler.cancel_dump_traceback_later()
            with self._changed:
                self._step = None
                self._changed.notify()

    def _watch(self) -> None:
        with self._changed:
            while True:
                if self._step is None:
                    self._changed.wait()
                    continue
                step, limit, deadline, code = self._step
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    break
                self._changed.wait(remaining)
        _write_stderr(
            f"[FATAL] [{time.time():.9f}] [{self.name}]: teardown step '{step}' overran its limit of "
            f"{limit:g} s: exiting with code {code} without it\n"
        )
        _flush_streams(timeout_s=0.5)
        os._exit(code)


def _write_stderr(text: str) -> None:
    with contextlib.suppress(OSError):
        os.write(2, text.encode(errors="replace"))


def _flush_streams(timeout_s: float) -> None:
    """Flush stdout and stderr in a thread of their own, waited for at most timeout_s (a stream's
    lock may be held by the hung thread)."""

    def flush() -> None:
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()

    flusher = threading.Thread(target=flush, daemon=True)
    flusher.start()
    flusher.join(timeout_s)


def _stall(hold_gil: bool) -> None:
    """The test hook of TEARDOWN_STALL_ENV: block for an hour, in C with the GIL held if hold_gil."""
    if hold_gil:
        import ctypes

        ctypes.PyDLL(None).sleep(3600)  # PyDLL: the GIL stays held during the call
    else:
        time.sleep(3600)


class _NativeExitTimer:
    """A POSIX timer that calls _exit(code) in a thread glibc starts (SIGEV_THREAD): no GIL needed.

    Linux with glibc only; start() returns None elsewhere (the Python and faulthandler
    watchers remain).
    """

    SIGEV_THREAD = 2
    CLOCK_MONOTONIC = 1

    def __init__(self, libc, timer_id) -> None:
        self._libc, self._timer_id = libc, timer_id

    @classmethod
    def start(cls, code: int, after_s: float) -> _NativeExitTimer | None:
        """_exit(code) after_s from now, unless cancelled."""
        import ctypes

        class SigEvent(ctypes.Structure):  # struct sigevent of glibc (64 bytes)
            _fields_ = [
                ("sigev_value", ctypes.c_void_p),  # union sigval: the argument of the function
                ("sigev_signo", ctypes.c_int),
                ("sigev_notify", ctypes.c_int),
                ("sigev_notify_function", ctypes.c_void_p),
                ("sigev_notify_attributes", ctypes.c_void_p),
                ("_pad", ctypes.c_int * 8),
            ]

        class Timespec(ctypes.Structure):
            _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]

        class Itimerspec(ctypes.Structure):
            _fields_ = [("it_interval", Timespec), ("it_value", Timespec)]

        if not sys.platform.startswith("linux") or ctypes.sizeof(SigEvent) != 64:
            return None
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            event = SigEvent(
                sigev_value=code or None,
                sigev_notify=cls.SIGEV_THREAD,
                sigev_notify_function=ctypes.cast(libc._exit, ctypes.c_void_p).value,
            )
            timer_id = ctypes.c_void_p()
            if libc.timer_create(cls.CLOCK_MONOTONIC, ctypes.byref(event), ctypes.byref(timer_id)) != 0:
                return None
            sec, frac = divmod(max(after_s, 1e-3), 1.0)
            spec = Itimerspec(it_value=Timespec(int(sec), int(frac * 1e9)))
            if libc.timer_settime(timer_id, 0, ctypes.byref(spec), None) != 0:
                libc.timer_delete(timer_id)
                return None
        except (AttributeError, OSError):
            return None
        return cls(libc, timer_id)

    def cancel(self) -> None:
        self._libc.timer_delete(self._timer_id)


def exit_now(code: int) -> None:
    """End the process once a node shut down in order: flushed, without the interpreter's teardown.

    Measured: tearing down the modules of a node process (sympy's caches, numba's and
    LLVM's finalisers) takes 0.3-1.7 s after everything the node owns is closed; nothing of
    the run is left to it (the bag is closed, every publisher acknowledged, rclpy shut down).
    """
    import logging

    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(code)


ACK_TIMEOUT_S = 5.0  # at shutdown, for all publishers together
SPIN_POLL_S = 0.05  # how soon a spinning node sees SHUTDOWN


def drain(executor, limit_s: float = 10.0, nodes=None) -> int:
    """Handle what is queued in the readers of the executor's nodes (or of nodes); the count taken.

    Bounded by what is outstanding, not by a quiet period (a node's timer would break any
    quiet period): each subscription is taken from directly, as the executor would, and
    its callback called, until a pass over every subscription finds nothing (or limit_s
    passed).  In a run, every publisher waits for its subscribers' acknowledgements before
    its node exits and the runner stops a node only after those it hears from, so what is
    outstanding then is in the readers.
    """
    deadline = time.monotonic() + limit_s
    nodes = list(executor.get_nodes() if nodes is None else nodes)
    taken = 0
    while time.monotonic() < deadline:
        found = 0
        for node in nodes:
            for sub in list(node.subscriptions):
                while time.monotonic() < deadline:
                    with sub.handle:
                        got = sub.handle.take_message(sub.msg_type, sub.raw)
                    if got is None:
                        break
                    found += 1
                    sub.callback(got[0])
        taken += found
        if not found:
            break
    return taken
