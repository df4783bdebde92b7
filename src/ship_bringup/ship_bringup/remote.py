"""`ship-sim node ROLE SCENARIO`: one role of a run whose plant runs on another machine.

  ship-sim node controller SCENARIO --domain-id N [--discovery subnet|peers:HOST,...] [--out DIR]

The role's node is started as `ship-sim run` would start it (the same module, namespace
/ship, the scenario file as --params-file; the role's section checked first, with discovery
off), on the run's domain, and watched from a participant of this process until the run
ends: the run's plant (the publisher of /ship/odom) appears within --startup-timeout, it
steps (/clock), and then its final /diagnostics arrives or it leaves the graph, and the
node is stopped as the runner stops a client (SIGINT, SIGTERM, SIGKILL).  The exit code is
the node's; 1 with one line when the plant never appeared, when its /clock went silent for
longer than the plant waits for an input (its host unreachable: a network gone) or when
the node ended first; 2 a bad option or scenario; 128 + N a signal.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .discovery import Discovery
    from .scenario import Scenario

NAMESPACE = "/ship"
STARTUP_TIMEOUT_S = 300.0  # for the run to start elsewhere: someone walks to the other computer
SILENCE_MARGIN_S = 3.0  # beyond the plant's input_timeout, before a silent /clock ends the node
END_GRACE_S = 10.0  # after the plant's final /diagnostics, for it to leave (its acknowledgements: 5 s)


@dataclass
class RoleResult:
    exit_code: int
    message: str | None  # why the node was stopped other than by the run's end, one line
    plant_result: str | None = None  # the plant's final /diagnostics: "exit code N: why"
    log_path: Path | None = None


def add_parser(sub) -> None:
    """The `node` subcommand of ship-sim."""
    p = sub.add_parser(
        "node",
        help="run one role of a scenario (controller, disturbance) here, for a run on another machine",
        description="ship-sim node ROLE SCENARIO --domain-id N [--discovery ...]: the role's node on the "
        "run's domain until the run ends (the run: ship-sim run SCENARIO --remote ROLE elsewhere)",
    )
    p.add_argument("role", help="controller or disturbance: the scenario's section of that name")
    p.add_argument("scenario", help="the run's scenario: a params file or a packaged scenario's name")
    p.add_argument(
        "--domain-id", type=int, help="the run's ROS_DOMAIN_ID (default: the shell's ROS_DOMAIN_ID)"
    )
    p.add_argument(
        "--discovery",
        metavar="localhost|subnet|peers:HOST[,HOST...]",
        help="as the run's: localhost (default), subnet, or peers: the run's host(s)",
    )
    p.add_argument("--out", type=Path, help="folder for the node's log, new or empty (default: runs/...)")
    p.add_argument(
        "--startup-timeout",
        type=float,
        default=STARTUP_TIMEOUT_S,
        help=f"wall seconds to wait for the run's plant to appear (default {STARTUP_TIMEOUT_S:g})",
    )
    p.add_argument("--wall-timeout", type=float, default=3600.0, help="stop after this many wall seconds")


def main(args) -> int:
    """ship-sim node: the node's exit code; 2 a bad option or scenario (nothing started)."""
    from .discovery import DiscoveryError, parse_discovery
    from .runner import RunError
    from .scenario import ScenarioError, load_scenario

    try:
        try:
            discovery = parse_discovery(args.discovery) if args.discovery is not None else None
        except DiscoveryError as exc:
            raise RunError(str(exc)) from None
        domain_id = args.domain_id
        if domain_id is None and os.environ.get("ROS_DOMAIN_ID", "").strip():
            text = os.environ["ROS_DOMAIN_ID"].strip()
            if not text.isdigit():
                raise RunError(f"ROS_DOMAIN_ID={text!r} (the shell's): not an integer 0-232")
            domain_id = int(text)
        if domain_id is None:
            raise RunError(
                "--domain-id: give the run's ROS_DOMAIN_ID (ship-sim run prints it: "
                "'... on ROS_DOMAIN_ID N'), or export ROS_DOMAIN_ID"
            )
        scenario = load_scenario(args.scenario)
        out = args.out or Path("runs") / f"{scenario.name}-{args.role}-{datetime.now():%Y%m%d-%H%M%S}"
        result = run_role(
            scenario,
            args.role,
            domain_id,
            out,
            discovery,
            startup_timeout=args.startup_timeout,
            wall_timeout=args.wall_timeout,
            announce=lambda text: print(f"ship-sim node: {text}", flush=True),
        )
    except (ScenarioError, RunError) as exc:
        print(f"ship-sim node: {exc}", file=sys.stderr)
        return 2
    if result.plant_result:
        print(f"ship-sim node: the run's plant ended: {result.plant_result}", flush=True)
    if result.message:
        print(f"ship-sim node: {args.role}: {result.message}", file=sys.stderr)
    print(f"ship-sim node: {args.role} exited with code {result.exit_code}; log {result.log_path}")
    return result.exit_code


def check_role(scenario: Scenario, role: str) -> None:
    """RunError naming the role when it is no client of the plant or not in the scenario."""
    from .runner import REMOTE_ROLES, RunError

    if role not in REMOTE_ROLES:
        raise RunError(
            f"node {role}: only a client of the plant runs apart from it: one of {', '.join(REMOTE_ROLES)} "
            "(the plant and the recorder run with ship-sim run)"
        )
    if role not in scenario.nodes:
        raise RunError(
            f"node {role}: scenario {scenario.path} has no node '{role}' (its nodes: "
            f"{', '.join(scenario.nodes)})"
        )


def run_role(
    scenario: Scenario,
    role: str,
    domain_id: int,
    out_dir: Path,
    discovery: Discovery | None = None,
    startup_timeout: float = STARTUP_TIMEOUT_S,
    wall_timeout: float = 3600.0,
    announce: Callable[[str], None] | None = None,
) -> RoleResult:
    """Start role's node on domain_id and keep it until the run's plant is done; RunError/ScenarioError
    (nothing started, out_dir not created) for a bad option or section."""
    import math

    from .discovery import applied, discovery_off
    from .processes import MAX_DOMAIN, NodeProcess, node_module
    from .runner import RunError, check_out_dir, create_out_dir
    from .validate import validate

    check_role(scenario, role)
    if not 0 <= domain_id <= MAX_DOMAIN:
        raise RunError(f"--domain-id {domain_id}: outside 0-{MAX_DOMAIN}, the ids ROS 2 allows")
    for name, value in (("--startup-timeout", startup_timeout), ("--wall-timeout", wall_timeout)):
        if not (math.isfinite(value) and value > 0):
            raise RunError(f"{name} {value}: needs a finite number of wall seconds above 0")
    check_out_dir(out_dir)
    plant = scenario.parameters.get("plant", {})
    silence_s = float(plant.get("input_timeout", 2.0)) + SILENCE_MARGIN_S
    others = tuple(n for n in scenario.nodes if n != role)
    with _Signals() as stop, applied(discovery):
        with discovery_off():  # its check builds the node in-process: it must not join the run
            validate(scenario, {}, domain_id, skip=others)
        create_out_dir(out_dir)
        process = NodeProcess.start(
            role,
            scenario.path,
            domain_id,
            out_dir / "logs",
            namespace=NAMESPACE,
            module=node_module(role, scenario.parameters[role]),
        )
        where = f"ROS_DOMAIN_ID {domain_id}" + (f", {discovery.describe()}" if discovery else "")
        if announce is not None:
            announce(f"{role} started ({where}); waiting for the run's plant")
        result = RoleResult(exit_code=1, message=None, log_path=process.log_path)
        watch = None
        try:
            watch = _RunWatch(domain_id)
            start = time.monotonic()
            seen_plant = None  # monotonic time the plant appeared
            ended_at = None  # its final /diagnostics
            stepping = False
            while True:
                watch.spin(0.05)
                now = time.monotonic()
                if stop.received:
                    result.message = f"interrupted ({stop.received})"
                    break
                if process.poll() is not None:
                    if ended_at is None:
                        result.message = (
                            f"the node ended before the run (code {process.poll()}):\n{process.last_lines()}"
                        )
                    break
                if now - start > wall_timeout:
                    result.message = "still running at the wall-clock deadline (--wall-timeout)"
                    break
                plants = watch.plants()
                if seen_plant is None:
                    if plants:
                        seen_plant = now
                        if announce is not None:
                            announce("the run's plant appeared")
                    elif now - start > startup_timeout:
                        result.message = (
                            f"no run's plant (publisher of {NAMESPACE}/odom) appeared on {where} within "
                            f"--startup-timeout {startup_timeout:g} s"
                        )
                        break
                    continue
                if watch.last_clock is not None and not stepping:
                    stepping = True
                    if announce is not None:
                        announce("the run is stepping (its first /clock)")
                if watch.final is not None and ended_at is None:
                    ended_at = now
                    result.plant_result = watch.final
                if not plants:  # the plant left the graph: the run is over
                    if ended_at is None:
                        result.plant_result = "it left the graph without its final /diagnostics"
                        ended_at = now
                    break
                if ended_at is not None and now - ended_at > END_GRACE_S:
                    break
                if ended_at is None and watch.last_clock is not None and now - watch.last_clock > silence_s:
                    result.message = (
                        f"the run's /clock has been silent for {now - watch.last_clock:.1f} s, longer than "
                        f"its plant waits for an input (input_timeout + {SILENCE_MARGIN_S:g} s): its host "
                        f"unreachable or the run gone ({where})"
                    )
                    break
        finally:
            if watch is not None:
                watch.close()
            code = process.poll()
            if code is None:
                code = process.stop(10.0, 5.0)
            if stop.received:
                result.exit_code = 128 + signal.Signals[stop.received].value
            elif result.message is not None:  # stopped for another reason than the run's end
                result.exit_code = code if code != 0 else 1
            else:
                result.exit_code = code
    return result


class _RunWatch:
    """This process's participant on the run's domain: the plant's presence, /clock, its last /diagnostics."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("ship_sim_node_watch", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.last_clock: float | None = None
        self.final: str | None = None
        best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.node.create_subscription(Clock, "/clock", self._on_clock, best_effort)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 50)

    def _on_clock(self, _msg) -> None:
        self.last_clock = time.monotonic()

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.hardware_id == "ship_plant" and "exit_code" in values:
                self.final = f"exit code {values['exit_code']}: {values.get('result', '')}"

    def plants(self) -> int:
        return self.node.count_publishers(f"{NAMESPACE}/odom")

    def spin(self, timeout: float) -> None:
        end = time.monotonic() + timeout
        while (left := end - time.monotonic()) > 0:
            self.executor.spin_once(timeout_sec=left)

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        self.context.try_shutdown()


class _Signals:
    """SIGINT, SIGTERM, SIGHUP note the signal (main thread only): the node is then stopped in order."""

    def __init__(self) -> None:
        self.received: str | None = None
        self._previous: dict = {}

    def __enter__(self) -> _Signals:
        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
                self._previous[signum] = signal.signal(signum, self._note)
        return self

    def _note(self, signum, _frame) -> None:
        self.received = self.received or signal.Signals(signum).name

    def __exit__(self, *exc) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
