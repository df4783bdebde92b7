"""A node process's life: start-up, executors, stop signals, the ordered shutdown, exit codes."""

from __future__ import annotations

import os
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable

import rclpy
from rclpy.duration import Duration
from rclpy.experimental import EventsExecutor
from rclpy.signals import SignalHandlerOptions

from .teardown import Teardown, exit_now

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


# Set by SIGINT, SIGTERM or SIGHUP in a node process: every loop of the node checks it.
SHUTDOWN = threading.Event()
SHUTDOWN_SIGNAL: dict[str, str] = {}  # {"name": "SIGTERM"} once a signal came
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def _on_stop_signal(signum, _frame) -> None:
    SHUTDOWN_SIGNAL.setdefault("name", signal.Signals(signum).name)
    SHUTDOWN.set()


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


# The executor of every node process (docs/performance.md, "Executors"): measured per node with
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


def wants_help(argv: list[str]) -> bool:
    """-h or --help among a node program's own arguments (those before --ros-args)."""
    own = argv[1 : argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    return "-h" in own or "--help" in own


def print_parameters(make_node: Callable[[], object], name: str) -> int:
    """Print the node's parameters (type, default, range, whether settable while running,
    description) as it declares them (ship_graph.parameters.declare); the exit code (0).

    The node is built with its defaults, with discovery off, in a temporary working folder
    (what it writes at start goes there and is removed); a node that refuses its defaults
    (the recorder needs output_dir) has declared its parameters by then.
    """
    from rcl_interfaces.msg import ParameterType

    from . import parameters

    kinds = {v: k[10:].lower() for k, v in vars(ParameterType).items() if k.startswith("PARAMETER_")}
    previous = os.getcwd()
    parameters.DECLARED = []
    with tempfile.TemporaryDirectory(prefix=f"{name}-help-") as folder:
        os.chdir(folder)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "OFF"
        context = rclpy.Context()
        rclpy.init(args=["--ros-args", "--log-level", "fatal"], context=context)
        try:
            make_node(context=context).destroy_node()
        except Exception:  # noqa: BLE001 - a required parameter without a default: declared already
            pass
        finally:
            context.try_shutdown()
            os.chdir(previous)
    lines = [f"{name}: its ROS parameters (set with --ros-args -p NAME:=VALUE or --params-file FILE)"]
    for parameter, value, d in sorted(parameters.DECLARED, key=lambda e: e[0]):
        ranges = [(f"{r.from_value:g}", f"{r.to_value:g}") for r in d.floating_point_range]
        ranges += [(str(r.from_value), str(r.to_value)) for r in d.integer_range]
        extra = [f"range [{low}, {high}]" for low, high in ranges]
        if d.additional_constraints:
            extra.append(d.additional_constraints)
        extra.append("read-only" if d.read_only else "settable while running")
        kind = kinds.get(d.type, type(value).__name__)
        lines.append(f"  {parameter} ({kind}, default {value!r}; {', '.join(extra)})")
        if d.description:
            lines.append(f"      {d.description}")
    print("\n".join(lines))
    return 0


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
    if wants_help(sys.argv):
        exit_now(print_parameters(make_node, name))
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
