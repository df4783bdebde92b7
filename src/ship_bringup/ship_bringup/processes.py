"""Start ROS nodes as processes on a private DDS domain, and stop them cleanly.

ros2 launch is not available with the PyPI wheels, so this is the launch layer:
each node is `python -m <module> --ros-args ...`, its output goes to a log file.
"""

from __future__ import annotations

import contextlib
import ctypes
import fcntl
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

# Node name in a scenario file -> the module that runs it.
NODE_MODULES = {
    "plant": "ship_plant.plant_node",
    "controller": "ship_controller.controller_node",
    "disturbance": "ship_disturbance.disturbance_node",
    "recorder": "ship_recorder.recorder_node",
    "sensors": "ship_sensors.sensor_node",
    "estimator": "ship_sensors.estimator_node",
}
# A scenario whose controller section has a `baseline` group runs the baseline controller node
# (ship_controller.baseline_controller_node: los_pid, los_ismc, backstepping, dp_pid) as its
# controller: same node name, topics and lockstep, another law.
BASELINE_CONTROLLER_MODULE = "ship_controller.baseline_controller_node"
CONTAINER_MODULE = "ship_bringup.container"  # several nodes in one process (--compose)
# Fast DDS default ports (RTPS spec 9.6.1.1): PB + DG * domain, PB = 7400, DG = 250;
# participant 0 binds the metatraffic unicast port PB + DG * domain + 10 on that domain.
# ROS 2 allows 0-232; 0-101 are clear of Linux's ephemeral ports (32768-60999, ROS 2's
# ROS_DOMAIN_ID documentation), so automatic ids are taken from 1-101.
MAX_DOMAIN = 232
MAX_SAFE_DOMAIN = 101


def node_module(name: str, parameters: dict | None = None) -> str:
    """The module a scenario's node `name` runs, given its ros__parameters."""
    if name == "controller" and isinstance(parameters, dict) and "baseline" in parameters:
        return BASELINE_CONTROLLER_MODULE
    return NODE_MODULES[name]


class DomainBusyError(RuntimeError):
    """The requested ROS_DOMAIN_ID is held by another run, or no automatic one is free."""


class DomainLock:
    """A DDS domain id reserved for this process: a lock file plus a check that no one uses it."""

    def __init__(self, domain_id: int | None = None) -> None:
        if domain_id is not None and not 0 <= domain_id <= MAX_DOMAIN:
            raise ValueError(f"ROS_DOMAIN_ID {domain_id} is outside 0-{MAX_DOMAIN}")
        candidates = [domain_id] if domain_id is not None else _candidate_domains()
        for candidate in candidates:
            handle = open(Path("/tmp") / f"ship_sil_domain_{candidate}.lock", "w")  # noqa: SIM115
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                handle.close()
                continue
            if domain_id is not None or _domain_looks_free(candidate):
                self.domain_id, self._handle = candidate, handle
                return
            handle.close()
        raise DomainBusyError(
            f"ROS_DOMAIN_ID {domain_id} is in use by another run "
            f"(it holds /tmp/ship_sil_domain_{domain_id}.lock)"
            if domain_id is not None
            else f"no free ROS_DOMAIN_ID found in 1-{MAX_SAFE_DOMAIN}"
        )

    def release(self) -> None:
        self._handle.close()

    def __enter__(self) -> DomainLock:
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _candidate_domains() -> list[int]:
    # a random start spreads simultaneous runs apart, and keeps consecutive runs of one
    # process off the domain its last run used (DDS state of exited participants lingers)
    start = random.randrange(1, MAX_SAFE_DOMAIN + 1)
    return [1 + (start - 1 + i) % MAX_SAFE_DOMAIN for i in range(MAX_SAFE_DOMAIN)]


def _domain_looks_free(domain_id: int) -> bool:
    port = 7400 + 250 * domain_id + 10
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        try:
            sock.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True


# Fast DDS's participant discovery: by default 5 initial announcements 100 ms apart, then
# one every 3 s; a participant that starts after another's initial burst waits up to that
# long to be matched (measured: 0.05 s or 1.9-2.4 s).  The runner's profile announces a
# participant 20 times 50 ms apart, then every 0.5 s (localhost: a few packets a second).
# A reliable writer heartbeats every 3 s by default, and a reader acknowledges the last
# samples only after a heartbeat: a node's wait for acknowledgements at shutdown took up to
# 3 s (measured 2.0 s for the plant).  Here: every 0.1 s.
FASTDDS_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="ship_sim_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>20</count>
            <period><sec>0</sec><nanosec>50000000</nanosec></period>
          </initialAnnouncements>
          <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="ship_sim_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
"""
PROFILE_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"  # what Fast DDS 2.14 reads


def fastdds_profile() -> str | None:
    """The runner's Fast DDS profile file (written once per user), or None if it cannot be written.

    SHIP_SIM_FASTDDS_PROFILE=0 leaves Fast DDS's defaults; a profile file the user set
    (FASTRTPS_DEFAULT_PROFILES_FILE) is always kept.
    """
    if os.environ.get("SHIP_SIM_FASTDDS_PROFILE", "1") == "0":
        return None
    path = Path(tempfile.gettempdir()) / f"ship_sim_fastdds_{os.getuid()}_{_digest(FASTDDS_PROFILE)}.xml"
    if not path.exists():
        try:
            scratch = path.with_suffix(f".{os.getpid()}.tmp")
            scratch.write_text(FASTDDS_PROFILE)
            os.replace(scratch, path)
        except OSError:
            return None
    return str(path)


def _digest(text: str) -> str:
    import hashlib

    return hashlib.sha256(text.encode()).hexdigest()[:12]


def ros_environment(domain_id: int) -> dict[str, str]:
    """The environment of every node of a run: its own domain, discovery on localhost only."""
    env = dict(os.environ)
    if PROFILE_ENV not in env and (profile := fastdds_profile()) is not None:
        env[PROFILE_ENV] = profile
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    return env


# Linux prctl(2): PR_SET_PDEATHSIG, the signal a child gets when the thread that forked it
# ends (with its process, SIGKILL included).  Looked up before any fork: the child only
# makes the call.
PR_SET_PDEATHSIG = 1
_LIBC = ctypes.CDLL(None, use_errno=True)
_PRCTL = _LIBC.prctl
_PRCTL.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong]
_PRCTL.restype = ctypes.c_int
SIGTERM = int(signal.SIGTERM)


def prctl(option: int, value: int) -> int:
    """prctl(2) with one argument: 0, or -1 on failure."""
    return _PRCTL(option, value, 0, 0, 0)


def _die_with_parent(parent_pid: int):
    """A preexec_fn: SIGTERM this child when the forking thread of the runner ends.

    Nodes take SIGTERM as SIGINT (the recorder closes its bag).  The setting survives
    execve; if the runner died between fork and prctl the child terminates itself.  The
    runner's run() forks from the thread that then waits for its nodes until they are
    stopped, so that thread ends only after its children or with the whole process.
    """

    def preexec() -> None:
        prctl(PR_SET_PDEATHSIG, SIGTERM)
        if os.getppid() != parent_pid:
            os.kill(os.getpid(), SIGTERM)

    return preexec


@dataclass
class NodeProcess:
    """One node running as a child process, its output in a log file."""

    name: str
    popen: subprocess.Popen  # or a forkserver.ForkedProcess (the same calls)
    log_path: Path
    _log: object = field(repr=False, default=None)
    stopped_with: str | None = None  # the last signal stop() had to send, None if it ended by itself
    members: tuple[str, ...] = ()  # the nodes it runs (a container: several); () means (name,)

    @property
    def nodes(self) -> tuple[str, ...]:
        return self.members or (self.name,)

    @classmethod
    def start(
        cls,
        name: str,
        params_file: Path | None,
        domain_id: int,
        log_dir: Path,
        namespace: str = "/ship",
        overrides: dict[str, object] | None = None,
        module: str | None = None,
        program: list[str] | None = None,
        argv: list[str] | None = None,
        members: tuple[str, ...] = (),
        server=None,
    ) -> NodeProcess:
        """program: the Python arguments before --ros-args, e.g. [script.py] or [-m, module].

        argv: the whole command after the interpreter instead (a container: its own arguments).
        server: a forkserver.ForkServer of the run; a packaged module (`-m` one it preloaded)
        is then forked from it instead of started afresh.
        """
        if argv is not None:
            cmd = [sys.executable, *argv]
        else:
            program = program or ["-m", module or NODE_MODULES[name]]
            cmd = [sys.executable, *program, "--ros-args", "-r", f"__ns:={namespace}"]
            if params_file is not None:
                cmd += ["--params-file", str(params_file)]
            for key, value in (overrides or {}).items():
                cmd += ["-p", f"{key}:={ros_arg(value)}"]
        log_dir.mkdir(parents=True, exist_ok=True)
        log_path = log_dir / f"{name}.log"
        if server is not None and cmd[1] == "-m" and server.preloaded(cmd[2]):
            if server.domain_id != domain_id:
                raise ValueError(f"{name}: the fork server runs domain {server.domain_id}, not {domain_id}")
            log_path.write_text("")
            popen = server.spawn(name, cmd[2], cmd[3:], log_path)
            return cls(name, popen, log_path, None, members=tuple(members))
        log = open(log_path, "w")  # noqa: SIM115 (closed in wait/stop)
        try:
            popen = subprocess.Popen(
                cmd,
                stdout=log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                env=ros_environment(domain_id),
                start_new_session=True,  # a terminal's Ctrl-C reaches the runner only: it stops them in order
                preexec_fn=_die_with_parent(os.getpid()),
            )
        except BaseException:
            log.close()
            raise
        return cls(name, popen, log_path, log, members=tuple(members))

    def poll(self) -> int | None:
        return self.popen.poll()

    def stop(self, sigint_timeout: float = 10.0, sigterm_timeout: float = 5.0) -> int:
        """SIGINT, then SIGTERM, then SIGKILL, each after a timeout; the exit code."""
        for sig, timeout in ((signal.SIGINT, sigint_timeout), (signal.SIGTERM, sigterm_timeout)):
            if self.popen.poll() is not None:
                break
            with contextlib.suppress(ProcessLookupError):
                self.popen.send_signal(sig)
            self.stopped_with = sig.name
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.popen.wait(timeout)
        if self.popen.poll() is None:
            self.stopped_with = "SIGKILL"
            self.popen.kill()
            self.popen.wait(5.0)
        self._close_log()
        return self.popen.returncode

    def wait(self, timeout: float) -> int | None:
        try:
            code = self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            return None
        self._close_log()
        return code

    def _close_log(self) -> None:
        if self._log is not None:
            self._log.close()
            self._log = None

    def last_lines(self, count: int = 15, node: str | None = None) -> str:
        """The last lines of the log; of a container, node's own lines (its logger's, its prints)."""
        try:
            lines = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return "(no log)"
        if node is not None and len(self.nodes) > 1:
            marks = (f".{node}]", f"{node}:", f"node '{node}'")
            lines = [line for line in lines if any(m in line for m in marks)]
        return "\n".join(lines[-count:])


def stop_all(
    processes: list[NodeProcess], sigint_timeout: float = 10.0, sigterm_timeout: float = 5.0
) -> None:
    """Stop processes together: SIGINT to all, then SIGTERM and SIGKILL to those still running
    after each timeout (one deadline for all, not one each)."""
    for sig, timeout in ((signal.SIGINT, sigint_timeout), (signal.SIGTERM, sigterm_timeout)):
        running = [p for p in processes if p.popen.poll() is None]
        if not running:
            break
        for p in running:
            with contextlib.suppress(ProcessLookupError):
                p.popen.send_signal(sig)
            p.stopped_with = sig.name
        deadline = time.monotonic() + timeout
        for p in running:
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.popen.wait(max(0.0, deadline - time.monotonic()))
    for p in processes:
        if p.popen.poll() is None:
            p.stopped_with = "SIGKILL"
            p.popen.kill()
            p.popen.wait(5.0)
        p._close_log()


def ros_arg(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(ros_arg(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str) and not isinstance(yaml.safe_load(value or "''"), str):
        # rcl reads a -p value as YAML: quote a string that would read as a number or a bool
        return "'" + value.replace("'", "''") + "'"
    return str(value)
