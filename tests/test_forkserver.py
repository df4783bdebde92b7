"""The runner's fork server (ship_bringup.forkserver): node processes forked from a process that
imported them, adopted by the runner, the same run as processes started afresh."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_faults import _messages

from ship_bringup.forkserver import ForkServer, ForkServerError
from ship_bringup.processes import NODE_MODULES, NodeProcess
from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario

SCENARIO = load_scenario("paper_uncertain_compensated")


def _stat(pid: int) -> list[str]:
    """/proc/PID/stat after the command name: state, ppid, pgrp, session, ..."""
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()


def test_forked_run_equals_a_run_of_fresh_processes(tmp_path, monkeypatch):
    seen: dict[str, tuple] = {}

    def look(processes, _domain_id):
        for name, process in processes.items():
            stat = _stat(process.popen.pid)
            comm = Path(f"/proc/{process.popen.pid}/comm").read_text().strip()
            seen[name] = (int(stat[1]), int(stat[3]), comm, type(process.popen).__name__)
        # ps / pgrep -f: each node's command line is the one it would have had started afresh
        # (the child sets it once adopted, just after this hook may run: wait a little)
        deadline = time.monotonic() + 10.0
        for name, process in processes.items():
            while True:
                argv = Path(f"/proc/{process.popen.pid}/cmdline").read_text().replace("\0", " ").split()
                if argv[1:3] == ["-m", NODE_MODULES[name]] or time.monotonic() > deadline:
                    break
                time.sleep(0.01)
            titles[name] = argv

    titles: dict[str, list[str]] = {}
    forked = run(SCENARIO, tmp_path / "forked", duration=2.0, on_started=look)
    assert forked.ok, forked.failures
    for name, argv in titles.items():
        assert argv[:3] == [sys.executable, "-m", NODE_MODULES[name]] and "--ros-args" in argv, (name, argv)
        assert "ship_bringup.forkserver" not in " ".join(argv), name
    # each node: the runner's own child (adopted), in a session of its own, named after the node
    assert set(seen) == {"plant", "controller", "disturbance", "recorder"}
    for name, (ppid, session, comm, kind) in seen.items():
        assert kind == "ForkedProcess", name
        assert ppid == os.getpid(), name
        assert session != os.getsid(0), name
        assert comm == name, (name, comm)
    monkeypatch.setenv("SHIP_SIM_FORKSERVER", "0")
    fresh = run(SCENARIO, tmp_path / "fresh", duration=2.0)
    assert fresh.ok, fresh.failures
    assert fresh.exit_codes == forked.exit_codes == dict.fromkeys(seen, 0)
    # the simulation, message for message (/diagnostics is status, not simulation output)
    reference = [m for m in _messages(tmp_path / "fresh" / "bag") if m[0] != "/diagnostics"]
    assert sum(1 for topic, _, _ in reference if topic == "/ship/odom") == 201
    assert [m for m in _messages(tmp_path / "forked" / "bag") if m[0] != "/diagnostics"] == reference


@pytest.fixture
def server(domain_id):
    with ForkServer(domain_id) as server:
        yield server


def test_a_forked_node_reports_its_exit_code_and_takes_signals(server, domain_id, tmp_path):
    params = tmp_path / "plant.yaml"
    params.write_text("/**/plant:\n  ros__parameters:\n    dt: -1.0\n")
    bad = NodeProcess.start("plant", params, domain_id, tmp_path / "logs", server=server)
    assert bad.wait(60.0) == 2  # a bad parameter: exit code 2, named in its own log
    assert "dt" in bad.last_lines()
    assert bad.log_path == tmp_path / "logs" / "plant.log"
    spinning = NodeProcess.start("disturbance", None, domain_id, tmp_path / "logs", server=server)
    with pytest.raises(subprocess.TimeoutExpired):
        spinning.popen.wait(0.5)  # a spinning node: the wait is bounded
    assert spinning.poll() is None
    assert spinning.stop(sigint_timeout=20.0) == 0  # SIGINT: it stops in order
    assert spinning.stopped_with == "SIGINT"
    killed = NodeProcess.start("disturbance", None, domain_id, tmp_path / "killed", server=server)
    with pytest.raises(ValueError, match="domain"):
        NodeProcess.start("plant", None, domain_id + 1, tmp_path / "other", server=server)
    killed.popen.kill()
    assert killed.popen.wait(10.0) == -signal.SIGKILL


def test_a_closed_server_refuses_to_fork(domain_id, tmp_path):
    server = ForkServer(domain_id)
    server.close()  # while it is still preloading: killed at once
    server.close()  # twice is harmless
    with pytest.raises(ForkServerError, match="closed"):
        server.spawn("plant", "ship_plant.plant_node", [], tmp_path / "plant.log")
