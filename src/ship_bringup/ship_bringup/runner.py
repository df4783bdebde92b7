"""Run a scenario: every node a process on a private domain, until the plant's duration ends."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from .processes import DomainLock, NodeProcess, wait_all
from .scenario import Scenario


@dataclass
class RunResult:
    out_dir: Path
    domain_id: int
    exit_codes: dict[str, int | None] = field(default_factory=dict)
    failures: dict[str, str] = field(default_factory=dict)  # node -> why, with its last log lines
    wall_time: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.failures


# Start order: observers and clients before the plant, so the plant finds them connected.
START_ORDER = ("recorder", "disturbance", "controller", "plant")


def run(
    scenario: Scenario,
    out_dir: Path,
    duration: float | None = None,
    domain_id: int | None = None,
    realtime: bool = False,
    wall_timeout: float = 600.0,
    extra_overrides: dict[str, dict[str, object]] | None = None,
    on_poll=None,
) -> RunResult:
    """Run until the plant exits, then stop the other nodes: SIGINT, SIGTERM after a timeout."""
    out_dir.mkdir(parents=True, exist_ok=True)
    overrides: dict[str, dict[str, object]] = {name: {} for name in scenario.nodes}
    if duration is not None:
        overrides["plant"]["duration"] = float(duration)
    if realtime:
        overrides["plant"]["time_mode"] = "realtime"
    if "recorder" in scenario.nodes:
        overrides["recorder"]["output_dir"] = str(out_dir / "bag")
    # Every other node of the run listens to odom: the plant waits for all of them before step 0.
    overrides["plant"]["min_odom_subscribers"] = len(scenario.nodes) - 1
    for node, values in (extra_overrides or {}).items():
        overrides[node].update(values)

    start = time.monotonic()
    with DomainLock(domain_id) as lock:
        result = RunResult(out_dir=out_dir, domain_id=lock.domain_id)
        processes: dict[str, NodeProcess] = {}
        try:
            for name in sorted(scenario.nodes, key=START_ORDER.index):
                processes[name] = NodeProcess.start(
                    name, scenario.path, lock.domain_id, out_dir / "logs", overrides=overrides[name]
                )
            plant = processes["plant"]
            deadline = start + wall_timeout
            while plant.poll() is None and time.monotonic() < deadline:
                dead = [p for p in processes.values() if p is not plant and p.poll() is not None]
                if dead:
                    for p in dead:
                        result.failures[p.name] = f"exited early with code {p.poll()}:\n{p.last_lines()}"
                    break
                if on_poll is not None:
                    on_poll()
                time.sleep(0.05)
            if plant.poll() is None and not result.failures:
                result.failures["plant"] = f"still running after wall_timeout = {wall_timeout} s"
        finally:
            for p in processes.values():  # the plant first: it is done or must stop first
                result.exit_codes[p.name] = p.stop() if p.poll() is None else p.wait(1.0)
            wait_all(list(processes.values()), time.monotonic() + 1.0)
        for name, code in result.exit_codes.items():
            if code not in (0, None) and name not in result.failures:
                result.failures[name] = f"exited with code {code}:\n{processes[name].last_lines()}"
    result.wall_time = time.monotonic() - start
    return result
