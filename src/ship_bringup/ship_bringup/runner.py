"""Run a scenario: every node a process on a private domain, until the plant's duration ends."""

from __future__ import annotations

import contextlib
import importlib.util
import math
import os
import re
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from .discovery import Discovery, applied, current, discovery_off
from .plan import graph_plan
from .processes import (
    CONTAINER_MODULE,
    MAX_DOMAIN,
    MAX_SAFE_DOMAIN,
    PROFILE_ENV,
    DomainBusyError,
    DomainLock,
    NodeProcess,
    fastdds_profile,
    node_module,
    stop_all,
)
from .scenario import Scenario, ScenarioError
from .validate import check_finite, validate


class RunError(ValueError):
    """A run that cannot start, naming the option at fault; raised before any node starts."""


@dataclass
class RunResult:
    out_dir: Path
    domain_id: int
    exit_codes: dict[str, int | None] = field(default_factory=dict)
    failures: dict[str, str] = field(default_factory=dict)  # node -> why, with its last log lines
    wall_time: float = 0.0
    real_time_factor: float | None = None  # simulated s per wall s while stepping
    sim_time: float = 0.0  # the latest simulated time the runner heard (the plant's /diagnostics), s
    duration: float = 0.0  # the plant's duration, s (0: until shut down)
    interrupted: str | None = None  # the signal that stopped the run (SIGINT, SIGTERM, SIGHUP)
    recovered: str | None = None  # what recover_bag rebuilt of a bag the recorder left unfinished

    @property
    def ok(self) -> bool:
        return not self.failures


# Stopped together, in these groups one after the other: the plant; its clients (they do not
# hear each other); the recorder, once everything it records has exited (and was acknowledged).
# The sensors stop with the clients, answering what odometry they lag by (an observer's record);
# the estimator after them, so that it has their last measurements.
STOP_GROUPS = (("plant",), ("controller", "disturbance", "sensors"), ("estimator",), ("recorder",))
CONTAINER = "container"  # the process name of the composed nodes (--compose)
# Signals that stop a run as SIGINT does: what `timeout`, systemd, docker stop and a closed
# terminal send.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
# (SIGINT, SIGTERM) timeouts of stop(): the recorder drains its queue (up to 10 s) and closes the
# bag before it exits; SIGKILL would leave the bag unfinished.
STOP_TIMEOUTS = {"recorder": (30.0, 10.0)}
# How long the runner waits, once the plant is stopped, for its last /diagnostics (the simulated
# time it stopped at); a plant killed with SIGKILL sends none (then the one before, at most a
# simulated second earlier, is what the run's result says).
FINAL_DIAGNOSTICS_S = 0.5
PLANT_INTERRUPTED = (
    5  # ship_graph.lifecycle.PLANT_EXIT_REASONS: the plant stopped by a signal (by the runner here)
)


def run(
    scenario: Scenario,
    out_dir: Path,
    duration: float | None = None,
    domain_id: int | None = None,
    realtime: bool = False,
    wall_timeout: float = 600.0,
    extra_overrides: dict[str, dict[str, object]] | None = None,
    progress: bool = False,
    on_started=None,
    programs: dict[str, list[str]] | None = None,
    compose: bool | str | tuple[str, ...] = False,
    domain_source: str = "--domain-id",
    announce: Callable[[int], None] | None = None,
    remote: tuple[str, ...] = (),
    discovery: Discovery | None = None,
) -> RunResult:
    """Run until the plant exits, then stop the other nodes: SIGINT, SIGTERM after a timeout.

    programs: node name -> the Python arguments of a program run as that node instead of
    the packaged one ([script.py] or [-m, module]; see node_program).  A bad option raises
    RunError, a bad scenario ScenarioError, both before out_dir is created or any node
    starts (with compose: before any node steps, and out_dir is removed again).  Called
    from the main thread, SIGINT, SIGTERM and SIGHUP stop the run in order.

    compose: nodes run in one process on one executor (ship_bringup.container): True the
    plant and its packaged clients (the recorder a process of its own), "all" every packaged
    node, a tuple of node names those (see _composed).

    domain_source: where domain_id came from, as the messages name it ("--domain-id", or
    "ROS_DOMAIN_ID" for the shell's); announce(domain) is called once the domain is held.

    remote: roles not started here (`--remote controller`): run elsewhere by `ship-sim node`,
    the plant waits for them as for a program of yours (startup_timeout), and the run's
    failure then names them, the domain and the discovery.  discovery: the range and peers
    of every participant of the run (ship_bringup.discovery), set in this process's
    environment while the run lasts; None: the environment's (LOCALHOST unless set).
    """
    programs = dict(programs or {})
    remote = tuple(remote)
    check_options(scenario, out_dir, duration, domain_id, wall_timeout, programs, domain_source)
    check_remote(scenario, remote, programs)
    plan = graph_plan(scenario, out_dir, duration, realtime)  # what the launch file starts too
    overrides = {node.name: dict(node.overrides) for node in plan}
    for node, values in (extra_overrides or {}).items():
        overrides[node].update(values)
    if programs or remote:  # a client not of this package: the plant settles before step 0 (plan)
        overrides["plant"].pop("graph_settle", None)

    start = time.monotonic()
    # the runner's own participant (progress, /clock) discovers as fast as the nodes
    if PROFILE_ENV not in os.environ and (profile := fastdds_profile()) is not None:
        os.environ[PROFILE_ENV] = profile
    not_here = {**programs, **dict.fromkeys(remote, [])}  # started by the user: not composed
    composed = _composed(scenario, not_here, compose) if compose else []
    # packaged node processes: the container (if any) and every other node not a program of yours
    packaged = bool(composed) + len(set(scenario.nodes) - set(composed) - set(not_here))
    with (
        _StopSignals() as stop,
        applied(discovery),
        _domain_lock(domain_id, domain_source) as lock,
        _fork_server(lock.domain_id, packaged) as server,
    ):
        if announce is not None:
            announce(lock.domain_id)
        result = RunResult(out_dir=out_dir, domain_id=lock.domain_id, duration=_duration(scenario, duration))
        processes: dict[str, NodeProcess] = {}
        # raises ScenarioError before any node starts (the composed nodes: the container checks them)
        if composed:
            check_finite(scenario)
        # on a network the check's in-process nodes must not join the run's domain: discovery off
        with discovery_off() if discovery is not None else contextlib.nullcontext():
            # said only if the check is slow (compiling), so that a refusal stays one line
            slow_check = threading.Timer(SLOW_CHECK_S, _say_building)
            slow_check.daemon = True
            try:
                validate(
                    scenario,
                    overrides,
                    lock.domain_id,
                    skip=tuple(not_here) + tuple(composed),
                    building=slow_check.start if announce is not None else None,
                )
            finally:
                slow_check.cancel()
        out_existed = out_dir.exists()
        create_out_dir(out_dir)
        # The progress listener costs the runner 0.25 s (rclpy, a participant): built while the fork
        # server preloads, or else once the node processes are started, not before them.
        monitor = ProgressMonitor(lock.domain_id, result.duration, show=progress) if server else None
        ended_by_themselves: set[str] = set()
        try:
            if composed:
                processes[CONTAINER] = _start_container(
                    scenario, composed, overrides, lock.domain_id, out_dir, out_existed, server
                )
            for node in plan:
                if stop.received:
                    break
                if node.name in composed or node.name in remote:
                    continue
                processes[node.name] = NodeProcess.start(
                    node.name,
                    node.params_file,
                    lock.domain_id,
                    out_dir / "logs",
                    namespace=node.namespace,
                    overrides=overrides[node.name],
                    program=programs.get(node.name),
                    server=server,
                    module=node.module,
                )
            if server is not None:
                server.close()  # every node forked: nothing more to start
            if monitor is None:
                monitor = ProgressMonitor(lock.domain_id, result.duration, show=progress)
            if on_started is not None and not stop.received:  # a hook for tests: the processes, the domain
                on_started(processes, lock.domain_id)
            if not stop.received:
                _supervise(processes, monitor, start + wall_timeout, result, stop)
        except KeyboardInterrupt:  # SIGINT with Python's own handler (run() called from another thread)
            stop.received = stop.received or "SIGINT"
        finally:
            result.interrupted = stop.received  # a signal from here on does not change the course
            ended_by_themselves = {name for name, p in processes.items() if p.poll() is not None}
            # The plant first, then its clients together; the recorder last: it takes its queue
            # before closing.  A process is stopped with the group of the first node it runs.
            for group in STOP_GROUPS:
                members = [p for p in processes.values() if p.nodes[0] in group]
                timeouts = max((STOP_TIMEOUTS.get(n, ()) for p in members for n in p.nodes), default=())
                stop_all(members, *timeouts)
                if monitor is not None and "plant" in group:
                    # the plant's last /diagnostics, sent as it exits, has the simulated time it
                    # stopped at: the ones before are a simulated second apart
                    with contextlib.suppress(Exception):
                        monitor.poll_until_final(FINAL_DIAGNOSTICS_S if members else 0.0)
                    result.sim_time = monitor.sim_time
                    result.real_time_factor = monitor.close()
                    monitor = None
            for p in processes.values():
                codes = _member_codes(p)
                for name in p.nodes:
                    result.exit_codes[name] = codes.get(name, p.poll())
            ended_by_themselves = {
                n for p in processes.values() if p.name in ended_by_themselves for n in p.nodes
            }
        _judge(result, {n: p for p in processes.values() for n in p.nodes}, ended_by_themselves)
        plant = next((p for p in processes.values() if "plant" in p.nodes), None)
        if remote and plant is not None:
            _explain_remote(result, scenario, remote, plant, discovery)
        _recover_unfinished_bag(result)
    result.wall_time = time.monotonic() - start
    return result


def _composed(
    scenario: Scenario, programs: dict[str, list[str]], compose: bool | str | tuple[str, ...] = True
) -> list[str]:
    """The nodes --compose puts in the container, if at least two.

    True: the lockstep nodes (the plant and its packaged clients); the recorder stays a process
    of its own, on the other core (measured fastest: docs/performance.md, "Composition").  "all": every
    packaged node (but the recorder beside programs of the user's: it must stop after them).
    A tuple: those nodes.
    """
    if compose is True:
        names = [n for n in scenario.nodes if n not in programs and n != "recorder"]
    elif compose == "all":
        names = [n for n in scenario.nodes if n not in programs and not (programs and n == "recorder")]
    else:
        unknown = sorted(set(compose) - set(scenario.nodes))
        if unknown:
            raise RunError(
                f"--compose {','.join(compose)}: scenario {scenario.path} has no node {unknown[0]}"
            )
        taken = sorted(set(compose) & set(programs))
        if taken:
            raise RunError(f"--compose {','.join(compose)}: '{taken[0]}' is a program of yours (--node)")
        if "recorder" in compose and (programs or set(scenario.nodes) - set(compose)):
            raise RunError(  # it must stop after every node it records
                f"--compose {','.join(compose)}: the recorder composes only with every other node (all)"
            )
        names = [n for n in scenario.nodes if n in compose]
    # the container builds the packaged nodes; a baseline controller runs as a process of its own
    names = [n for n in names if node_module(n, scenario.parameters[n]) == node_module(n)]
    return names if len(names) >= 2 else []


def _start_container(
    scenario: Scenario,
    composed: list[str],
    overrides: dict[str, dict[str, object]],
    domain_id: int,
    out_dir: Path,
    out_existed: bool,
    server=None,
) -> NodeProcess:
    """Start the container and wait until it built its nodes; a bad parameter raises ScenarioError
    (out_dir removed again: nothing of the run is left) before any node steps."""
    import json

    spec = {"scenario": str(scenario.path), "nodes": {n: overrides[n] for n in composed}}
    # a file, not the JSON on the command line: rcl names the log file after the arguments
    spec_file = out_dir / "logs" / f"{CONTAINER}.json"
    spec_file.parent.mkdir(parents=True, exist_ok=True)
    spec_file.write_text(json.dumps(spec), encoding="utf-8")
    process = NodeProcess.start(
        CONTAINER,
        None,
        domain_id,
        out_dir / "logs",
        argv=["-m", CONTAINER_MODULE, str(spec_file)],
        members=tuple(composed),
        server=server,
    )
    while True:
        text = _read(process.log_path)
        if "[container] ready" in text:
            return process
        error = next((line for line in text.splitlines() if "[container] scenario error: " in line), None)
        if error is not None or process.poll() is not None:
            if process.wait(5.0) is None:
                process.stop(1.0, 1.0)
            import shutil

            shutil.rmtree(out_dir, ignore_errors=True)
            if out_existed:
                out_dir.mkdir(parents=True, exist_ok=True)
            if error is None:
                raise RunError(f"the container exited with code {process.poll()} while building its nodes")
            raise ScenarioError(error.split("[container] scenario error: ", 1)[1])
        time.sleep(0.005)


def _read(path: Path) -> str:
    try:
        return path.read_text(errors="replace")
    except OSError:
        return ""


def _member_codes(process: NodeProcess) -> dict[str, int]:
    """A container's own report of each node's exit code (`[container] exit NAME CODE`)."""
    if len(process.nodes) == 1 and process.name != CONTAINER:
        return {}
    codes = {}
    for line in _read(process.log_path).splitlines():
        if line.startswith("[container] exit "):
            name, code = line.split()[2:4]
            codes[name] = int(code)
    return codes


REMOTE_ROLES = ("controller", "disturbance")  # what --remote takes: the plant's clients
# The plant's inputs by role, as the plant names them in its log (ship_plant.plant_node).
_ROLE_TOPICS = {"controller": ("/control/", "/thrusters/"), "disturbance": ("/disturbance/",)}


def check_remote(scenario: Scenario, remote: tuple[str, ...], programs: dict[str, list[str]]) -> None:
    """RunError naming --remote: a role that is no client of this scenario's plant, or given twice."""
    for role in remote:
        if role not in REMOTE_ROLES:
            raise RunError(
                f"--remote {role}: runs elsewhere only as a client of the plant: --remote takes "
                f"{', '.join(r for r in REMOTE_ROLES if r in scenario.nodes) or 'no node of this scenario'}"
            )
        if role not in scenario.nodes:
            raise RunError(f"--remote {role}: scenario {scenario.path} has no node '{role}'")
        if role in programs:
            raise RunError(f"--remote {role}: '{role}' is also a program of yours (--node)")
        if remote.count(role) > 1:
            raise RunError(f"--remote {role}: given twice")


def scenario_argument(scenario: Scenario) -> str:
    """How another machine names the scenario: a packaged one by its name (its path is this
    machine's install), any other by its path (the same file must be there)."""
    from .scenario import packaged_scenarios

    packaged = packaged_scenarios().get(scenario.name)
    return (
        scenario.name
        if packaged is not None and packaged.resolve() == scenario.path.resolve()
        else str(scenario.path)
    )


def _explain_remote(
    result: RunResult, scenario: Scenario, remote: tuple[str, ...], plant: NodeProcess, discovery
) -> None:
    """A plant that ended for want of a remote role: say which role, on what domain, with what discovery."""
    code = result.exit_codes.get("plant")
    if code not in (3, 7) or "plant" not in result.failures:
        return
    # the plant's own words: "no node publishes /ship/control/wrench and subscribes ..." (exit 3),
    # "5 consecutive steps without an accepted wrench on /ship/control/wrench" (exit 7)
    said = [
        line
        for line in (plant.last_lines(40, node="plant") + "\n" + result.failures["plant"]).splitlines()
        if "no node publishes" in line or "consecutive steps without" in line
    ]
    missing = [r for r in remote if any(f in line for line in said for f in _ROLE_TOPICS[r])] or list(remote)
    how = discovery.describe() if discovery is not None else f"discovery from the environment: {current()}"
    roles = " and ".join(f"the remote {r}" for r in missing)
    options = " ".join(f"--remote {r}" for r in missing)
    if code == 3:
        timeout = scenario.parameters.get("plant", {}).get("startup_timeout", 30.0)
        result.failures["plant"] = (
            f"{options}: {roles} did not appear on ROS_DOMAIN_ID {result.domain_id} within "
            f"startup_timeout = {timeout:g} s ({how}); start it on its host with: ship-sim node "
            f"{missing[0]} {scenario_argument(scenario)} --domain-id {result.domain_id}"
            + (f" --discovery {discovery.option}" if discovery is not None else "")
            + f" (the plant: {result.failures['plant']})"
        )
    else:
        result.failures["plant"] += (
            f"; that input comes from {roles} ({options}, ROS_DOMAIN_ID {result.domain_id}, {how}): "
            "its host unreachable or its node gone"
        )


def _judge(result: RunResult, processes: dict[str, NodeProcess], ended_by_themselves: set[str]) -> None:
    """The failures of a finished run: OK only if the plant ended by itself with 0 and all else was clean."""
    at = _sim_time_text(result)
    if result.interrupted:
        closed = ", the bag closed" if result.exit_codes.get("recorder") == 0 else ""
        result.failures["runner"] = (
            f"interrupted ({result.interrupted}) at {at}: "
            f"every node stopped (plant, clients, recorder last){closed}"
        )
    for name, code in result.exit_codes.items():
        if name in result.failures:
            continue
        p = processes[name]
        if name not in ended_by_themselves:  # stopped by the runner: SIGINT is a clean end (the plant: 5)
            if code not in ((0, PLANT_INTERRUPTED) if name == "plant" else (0,)):
                tail = p.last_lines(node=name)
                result.failures[name] = (
                    f"did not stop cleanly on {p.stopped_with}: {_exit_text(code)}:\n{tail}"
                )
        elif name == "plant" and code != 0:
            result.failures["plant"] = plant_failure(code, at, p.last_lines(5, node=name))
        elif code not in (0, None):
            result.failures[name] = f"{_exit_text(code)}:\n{p.last_lines(node=name)}"


def _recover_unfinished_bag(result: RunResult) -> None:
    """A recorder that did not exit with 0, or a bag without metadata.yaml: rebuild the bag from disk."""
    bag = result.out_dir / "bag"
    code = result.exit_codes.get("recorder")
    if "recorder" not in result.exit_codes or not bag.is_dir():
        return
    if code == 0 and (bag / "metadata.yaml").exists():
        return
    from ship_recorder.bag_recovery import BagError, recover_bag

    try:
        note = recover_bag(bag).summary()
    except BagError as exc:
        note = f"bag not recovered: {exc}"
    except OSError as exc:  # a full disk fails the rebuilt copy too: recover it elsewhere later
        note = (
            f"bag not recovered here: {exc.strerror or exc}; copy {bag} where there is room and run "
            f"`ship-sim recover BAG` there (the chunks on disk are intact)"
        )
    result.recovered = note
    why = result.failures.get("recorder", "left the bag without metadata.yaml")
    result.failures["recorder"] = f"{why}\n{note}"


def plant_failure(code: int | None, at: str, log_tail: str = "") -> str:
    """One line: why the plant ended (ship_graph.lifecycle.PLANT_EXIT_REASONS by its exit code) and when."""
    from ship_graph.lifecycle import PLANT_EXIT_REASONS

    if code is None or code < 0:
        reason = _exit_text(code)
    else:
        reason = f"{PLANT_EXIT_REASONS.get(code, f'exited with code {code}')} (exit code {code})"
    own = [line for line in log_tail.splitlines() if "stopped at t =" in line]
    said = own[-1].split(": ", 1)[-1].strip() if own else ""
    if code == 8 and (topic := re.search(r"publishers? of (/\S+)", said)):
        # exit 8 covers odometry, /clock and the inputs: say which one, as the plant did
        reason = f"another publisher of {topic.group(1)} on the domain (exit code 8)"
    return f"stopped at {at}: {reason}" + (f"; the plant logged: {said}" if said else "")


def _exit_text(code: int | None) -> str:
    if code is None:
        return "still running"
    if code < 0:
        with contextlib.suppress(ValueError):
            return f"killed by {signal.Signals(-code).name}"
    return f"exited with code {code}"


def _sim_time_text(result: RunResult) -> str:
    of = f" of {result.duration:g} s" if result.duration > 0 else ""
    return f"simulated t = {result.sim_time:.2f} s{of}"


class _StopSignals:
    """While a run lasts: SIGINT, SIGTERM and SIGHUP only note the signal; the runner then stops in order.

    Signal handlers can be set in the main thread only; run() called from another thread
    keeps the process's handlers (SIGINT raises KeyboardInterrupt in the main thread).
    """

    def __init__(self) -> None:
        self.received: str | None = None
        self._previous: dict[int, object] = {}

    def _note(self, signum, _frame) -> None:
        if self.received is None:
            self.received = signal.Signals(signum).name

    def __enter__(self) -> _StopSignals:
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                self._previous[signum] = signal.signal(signum, self._note)
        return self

    def __exit__(self, *exc) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)


SLOW_CHECK_S = 5.0  # a scenario check that takes longer is compiling: said


def _say_building() -> None:
    print(
        "ship-sim: still checking the scenario's nodes (after an install, an update or with a "
        "new NUMBA_CACHE_DIR this compiles their kernels: up to a minute on 2 cores; then cached)",
        flush=True,  # on stdout, with the run's other news: stderr keeps a refusal to one line
    )


@contextlib.contextmanager
def _fork_server(domain_id: int, processes: int):
    """The run's fork server (ship_bringup.forkserver), preloading while the scenario is checked,
    for a run of at least two packaged node processes (for one it only adds a hand-over:
    `--compose all` measured 1.62 -> 1.82 s to the first /clock); None with
    SHIP_SIM_FORKSERVER=0.  Closed when the run's nodes are started, or at the end."""
    from .forkserver import ForkServer, fork_server_wanted

    if processes < 2 or not fork_server_wanted():
        yield None
        return
    server = ForkServer(domain_id)
    try:
        yield server
    finally:
        server.close()


def _domain_lock(domain_id: int | None, source: str = "--domain-id") -> DomainLock:
    try:
        return DomainLock(domain_id)
    except DomainBusyError as exc:
        option = f"{_domain_named(domain_id, source)}: " if domain_id is not None else ""
        if domain_id is None:
            hint = "give one with --domain-id"
        elif source == "--domain-id":
            hint = "choose another one or leave --domain-id out"
        else:
            hint = "export another one, unset ROS_DOMAIN_ID for a free one, or give --domain-id"
        raise RunError(f"{option}{exc}; {hint}") from None


def _domain_named(domain_id: int, source: str) -> str:
    """--domain-id 7, or ROS_DOMAIN_ID=7 (the shell's): how a message names the domain asked for."""
    return f"--domain-id {domain_id}" if source == "--domain-id" else f"{source}={domain_id} (the shell's)"


def check_options(
    scenario: Scenario,
    out_dir: Path,
    duration: float | None,
    domain_id: int | None,
    wall_timeout: float,
    programs: dict[str, list[str]],
    domain_source: str = "--domain-id",
) -> None:
    """Raise RunError naming the option at fault; touches nothing."""
    if duration is not None and not (math.isfinite(duration) and duration >= 0):
        raise RunError(f"--duration {duration}: needs a finite number of simulated seconds, 0 or more")
    if not (math.isfinite(wall_timeout) and wall_timeout > 0):
        raise RunError(f"--wall-timeout {wall_timeout}: needs a finite number of wall seconds above 0")
    if domain_id is not None and not 0 <= domain_id <= MAX_DOMAIN:
        raise RunError(
            f"{_domain_named(domain_id, domain_source)}: outside 0-{MAX_DOMAIN}, the ids ROS 2 allows "
            f"(0-{MAX_SAFE_DOMAIN} are clear of Linux's ephemeral ports)"
        )
    for name, program in programs.items():
        if name == "plant":  # the runner supervises the plant and judges the run by its exit code
            takes = ", ".join(n for n in scenario.nodes if n != "plant") or "no node of this scenario"
            raise RunError(
                f"--node plant={' '.join(program)}: the plant cannot be a program of yours (it steps the "
                f"run and its exit code decides it); --node takes {takes}"
            )
        if name not in scenario.nodes:
            raise RunError(
                f"--node {name}=...: scenario {scenario.path} has no node '{name}' "
                f"(its nodes: {', '.join(scenario.nodes)})"
            )
        check_program(name, program)
    check_out_dir(out_dir)


def node_program(spec: str) -> tuple[str, list[str]]:
    """'--node NAME=FILE.py', 'NAME=-m MODULE' or 'NAME=MODULE' -> (NAME, Python arguments)."""
    name, sep, target = (part.strip() for part in spec.partition("="))
    usage = f"--node {spec}: expected NODE=FILE.py or NODE=-m MODULE"
    if not sep or not name or not target:
        raise RunError(usage)
    if target.startswith("-m"):
        module = target[2:].strip()
        if not _MODULE_NAME.fullmatch(module):
            raise RunError(f"{usage} ('{module}' is not a module name)")
        return name, ["-m", module]
    path = Path(target)
    if path.suffix == ".py" or os.sep in target or path.exists():
        return name, [str(path.absolute())]
    if _MODULE_NAME.fullmatch(target):
        return name, ["-m", target]
    raise RunError(f"{usage} (no file {target})")


_MODULE_NAME = re.compile(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*")


def check_program(name: str, program: list[str]) -> None:
    if program[0] == "-m":
        module = program[1]
        sys.path.insert(0, os.getcwd())  # as the node's `python -m` will see it
        try:
            found = importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):
            found = False
        finally:
            sys.path.pop(0)
        if not found:
            raise RunError(f"--node {name}=-m {module}: no module {module} importable")
        return
    path = Path(program[0])
    try:
        with path.open("rb"):
            pass
    except OSError as exc:
        raise RunError(f"--node {name}={path}: cannot read it: {exc.strerror}") from None
    if not path.is_file():
        raise RunError(f"--node {name}={path}: not a file")


_KERNEL_FILESYSTEMS = ("proc", "sys")


def check_out_dir(out_dir: Path) -> None:
    """The output folder must be new or empty and writable: an earlier run's files are never touched."""
    where = f"--out {out_dir}"
    resolved = Path(os.path.abspath(out_dir))
    if len(resolved.parts) > 1 and resolved.parts[1] in _KERNEL_FILESYSTEMS:
        raise RunError(f"{where}: under /{resolved.parts[1]}, a kernel filesystem; choose a folder on disk")
    existing = resolved
    while not existing.exists() and not existing.is_symlink():
        existing = existing.parent
    try:
        if existing == resolved:
            if not resolved.is_dir():
                raise RunError(f"{where}: is a file, not a folder")
            if any(resolved.iterdir()):
                raise RunError(
                    f"{where}: exists and is not empty (an earlier run?); it was left as it is: "
                    "choose a new folder"
                )
        elif not existing.is_dir():
            raise RunError(f"{where}: {existing} is a file, not a folder")
        with tempfile.TemporaryFile(dir=existing):  # O_TMPFILE: nothing appears in the folder
            pass
    except OSError as exc:
        raise RunError(f"{where}: cannot write into {existing}: {exc.strerror}") from None


def create_out_dir(out_dir: Path) -> None:
    """Create out_dir and claim it: its logs/ folder is made by exactly one run (mkdir is atomic),
    so two runs started at once with the same --out cannot both pass check_out_dir and write."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "logs").mkdir()
    except FileExistsError:
        raise RunError(
            f"--out {out_dir}: another run started writing it (its logs/ appeared after the check); "
            "choose a new folder"
        ) from None
    except OSError as exc:
        raise RunError(f"--out {out_dir}: cannot create it: {exc.strerror}") from None


def _supervise(
    processes: dict[str, NodeProcess], monitor: ProgressMonitor, deadline: float, result, stop: _StopSignals
) -> None:
    """Until the plant exits: any other node that exits first is a failure, and so is the deadline."""
    plant = next(p for p in processes.values() if "plant" in p.nodes)
    while plant.poll() is None:
        if stop.received:
            return
        dead = [p for p in processes.values() if p is not plant and p.poll() is not None]
        for p in dead:
            codes = _member_codes(p)
            for name in p.nodes:
                code = codes.get(name, p.poll())
                result.failures[name] = f"exited early with code {code}:\n{p.last_lines(node=name)}"
        if dead:
            return
        if time.monotonic() > deadline:
            result.failures["plant"] = "still running at the wall-clock deadline (--wall-timeout)"
            return
        monitor.poll(0.05)


def _duration(scenario: Scenario, duration: float | None) -> float:
    return float(duration if duration is not None else scenario.parameters["plant"].get("duration", 0.0))


class ProgressMonitor:
    """A progress bar on stderr from the plant's /diagnostics: simulated time, real-time factor.

    The plant publishes /diagnostics once a simulated second (diagnostics_period) and at its
    end, stamped with its simulated time; /clock it publishes every step, and every reader of
    /clock in another process costs each of its publishes 60-130 us and a wake-up of that
    process (docs/performance.md): a progress bar does not need a hundred updates a second.
    """

    def __init__(self, domain_id: int, duration: float, show: bool = True) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.duration, self.show = duration, show
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("ship_sim_progress", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.sim_time = 0.0
        self.final = False  # the plant's last /diagnostics (exit_code among its values) came
        self.last_wall = 0.0  # monotonic time the latest plant's /diagnostics arrived
        self.first: tuple[float, float] | None = None  # (wall, sim) at the first of them
        self.stepping_wall_s: float | None = None  # the plant's own, in its last /diagnostics
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, qos)
        self.last_print = 0.0

    def _on_diagnostics(self, msg) -> None:
        if not any(s.hardware_id == "ship_plant" for s in msg.status):
            return  # another node's diagnostics
        self.sim_time = max(self.sim_time, msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
        self.final = self.final or any(v.key == "exit_code" for s in msg.status for v in s.values)
        for value in (v for s in msg.status for v in s.values if v.key == "stepping_wall_s"):
            self.stepping_wall_s = float(value.value)
        self.last_wall = time.monotonic()
        if self.first is None:
            self.first = (self.last_wall, self.sim_time)

    def rate(self) -> float | None:
        """Simulated over wall time while the plant stepped: from its last /diagnostics (its wall
        time from step 0 to its end), else between its first and latest /diagnostics heard (not
        start-up, not shut-down).  The first, at step 0, may come before this listener matched
        the plant: a run of a simulated second then had no figure."""
        if self.stepping_wall_s is not None and self.stepping_wall_s > 1e-3:
            return self.sim_time / self.stepping_wall_s
        if self.first is None or self.last_wall - self.first[0] < 1e-3:
            return None
        return (self.sim_time - self.first[1]) / (self.last_wall - self.first[0])

    def poll_until_final(self, timeout: float) -> None:
        """Spin until the plant's last /diagnostics (the one with its exit code) or timeout."""
        end = time.monotonic() + timeout
        while not self.final and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=max(0.0, min(0.05, end - time.monotonic())))

    def poll(self, timeout: float) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=max(0.0, end - time.monotonic()))
        if self.show and time.monotonic() - self.last_print > 0.25:
            self.last_print = time.monotonic()
            self._print()

    def _print(self, final: bool = False) -> None:
        import sys

        fraction = min(1.0, self.sim_time / self.duration) if self.duration > 0 else 0.0
        bar = "#" * int(30 * fraction) + "." * (30 - int(30 * fraction))
        rate = self.rate()
        rtf = f"{rate:6.1f}x real time" if rate is not None else "waiting for the plant"
        sys.stderr.write(f"\r[{bar}] {self.sim_time:8.2f} / {self.duration:.2f} s  {rtf}")
        if final:
            sys.stderr.write("\n")
        sys.stderr.flush()

    def close(self) -> float | None:
        if self.show:
            self._print(final=True)
        rate = self.rate()
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.context.try_shutdown()
        return rate
