"""Start ROS nodes as processes on a private DDS domain, and stop them cleanly.

ros2 launch is not available with the PyPI wheels, so this is the launch layer:
each node is `python -m <module> --ros-args ...`, its output goes to a log file.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import random
import signal
import socket
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

# Node name in a scenario file -> the module that runs it.
NODE_MODULES = {
    "plant": "ship_plant.plant_node",
    "controller": "ship_controller.controller_node",
    "disturbance": "ship_disturbance.disturbance_node",
    "recorder": "ship_bringup.recorder_node",
}
# Fast DDS default ports (RTPS spec 9.6.1.1): PB + DG * domain, PB = 7400, DG = 250;
# participant 0 binds the metatraffic unicast port PB + DG * domain + 10 on that domain.
_MAX_DOMAIN = 232


class DomainLock:
    """A DDS domain id reserved for this process: a lock file plus a check that no one uses it."""

    def __init__(self, domain_id: int | None = None) -> None:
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
        raise RuntimeError(
            f"ROS_DOMAIN_ID {domain_id} is in use by another run"
            if domain_id is not None
            else "no free ROS_DOMAIN_ID found in 1..232"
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
    start = random.randrange(1, _MAX_DOMAIN)
    return [1 + (start - 1 + i) % (_MAX_DOMAIN - 1) for i in range(_MAX_DOMAIN - 1)]


def _domain_looks_free(domain_id: int) -> bool:
    port = 7400 + 250 * domain_id + 10
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        try:
            sock.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True


def ros_environment(domain_id: int) -> dict[str, str]:
    """The environment of every node of a run: its own domain, discovery on localhost only."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    return env


@dataclass
class NodeProcess:
    """One node running as a child process, its output in a log file."""

    name: str
    popen: subprocess.Popen
    log_path: Path
    _log: object = field(repr=False, default=None)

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
    ) -> NodeProcess:
        cmd = [sys.executable, "-m", module or NODE_MODULES[name], "--ros-args", "-r", f"__ns:={namespace}"]
        if params_file is not None:
            cmd += ["--params-file", str(params_file)]
        for key, value in (overrides or {}).items():
            cmd += ["-p", f"{key}:={ros_arg(value)}"]
        log_dir.mkdir(parents=True, exist_ok=True)
        log_path = log_dir / f"{name}.log"
        log = open(log_path, "w")  # noqa: SIM115 (closed in wait/stop)
        popen = subprocess.Popen(
            cmd, stdout=log, stderr=subprocess.STDOUT, env=ros_environment(domain_id), start_new_session=True
        )
        return cls(name, popen, log_path, log)

    def poll(self) -> int | None:
        return self.popen.poll()

    def stop(self, sigint_timeout: float = 10.0, sigterm_timeout: float = 5.0) -> int:
        """SIGINT, then SIGTERM, then SIGKILL, each after a timeout; the exit code."""
        for sig, timeout in ((signal.SIGINT, sigint_timeout), (signal.SIGTERM, sigterm_timeout)):
            if self.popen.poll() is not None:
                break
            with contextlib.suppress(ProcessLookupError):
                self.popen.send_signal(sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.popen.wait(timeout)
        if self.popen.poll() is None:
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

    def last_lines(self, count: int = 15) -> str:
        try:
            return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-count:])
        except OSError:
            return "(no log)"


def ros_arg(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(ros_arg(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return str(value)
