"""Fixtures for integration tests over real DDS: a private domain, an rclpy context, node processes."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import rclpy
import yaml

from ship_bringup.processes import DomainLock, NodeProcess

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
# Each test takes a domain of its own; ship-sim honours the shell's ROS_DOMAIN_ID, so one
# exported by the developer would put every run of the suite on one domain.
os.environ.pop("ROS_DOMAIN_ID", None)


@pytest.fixture
def domain_id():
    with DomainLock() as lock:
        yield lock.domain_id


@pytest.fixture
def ros_context(domain_id):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    yield context
    context.try_shutdown()


def write_params(path: Path, sections: dict[str, dict]) -> Path:
    path.write_text(yaml.safe_dump({f"/**/{node}": {"ros__parameters": p} for node, p in sections.items()}))
    return path


@pytest.fixture
def start_node(domain_id, tmp_path):
    """start_node(name, params) runs a node process on the test's domain; all are stopped at teardown."""
    started: list[NodeProcess] = []

    def start(name: str, params: dict, module: str | None = None, namespace: str = "/ship") -> NodeProcess:
        params_file = write_params(tmp_path / f"{name}_{len(started)}.yaml", {name: params})
        log_dir = tmp_path / "logs" / namespace.strip("/")
        process = NodeProcess.start(name, params_file, domain_id, log_dir, namespace=namespace, module=module)
        started.append(process)
        return process

    yield start
    for process in started:
        process.stop(sigint_timeout=5.0)


RERUN_REPORT_LINES = 60  # of each failure that was run again


def pytest_terminal_summary(terminalreporter) -> None:
    """The failure of every test that was run again (pytest-rerunfailures, `make test`), its last
    lines: the summary (-rR) only names them, and a failure that passed on its rerun is otherwise
    lost with the run."""
    reports = terminalreporter.stats.get("rerun", [])
    if not reports:
        return
    terminalreporter.section("failures that were run again")
    for report in reports:
        text = getattr(report, "longreprtext", "") or str(report.longrepr or "")
        terminalreporter.write_line(f"--- {report.nodeid} ({report.when})")
        for line in text.splitlines()[-RERUN_REPORT_LINES:]:
            terminalreporter.write_line(line)
