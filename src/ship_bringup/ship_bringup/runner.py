"""Run a scenario: every node a process on a private domain, until the plant's duration ends."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from .processes import DomainLock, NodeProcess
from .scenario import Scenario
from .validate import validate


@dataclass
class RunResult:
    out_dir: Path
    domain_id: int
    exit_codes: dict[str, int | None] = field(default_factory=dict)
    failures: dict[str, str] = field(default_factory=dict)  # node -> why, with its last log lines
    wall_time: float = 0.0
    real_time_factor: float | None = None  # simulated s per wall s while stepping

    @property
    def ok(self) -> bool:
        return not self.failures


# Start order: observers and clients before the plant, so the plant finds them connected.
START_ORDER = ("recorder", "disturbance", "controller", "plant")
STOP_ORDER = ("plant", "controller", "disturbance", "recorder")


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
        clients = [n for n in scenario.nodes if n in ("controller", "disturbance")]
        if clients:
            overrides["recorder"]["clients"] = clients
    # The plant waits for the recorder (it hears odom, answers nothing) as for its clients.
    overrides["plant"]["observers"] = int("recorder" in scenario.nodes)
    for node, values in (extra_overrides or {}).items():
        overrides[node].update(values)

    start = time.monotonic()
    with DomainLock(domain_id) as lock:
        result = RunResult(out_dir=out_dir, domain_id=lock.domain_id)
        processes: dict[str, NodeProcess] = {}
        validate(scenario, overrides, lock.domain_id)  # raises ScenarioError before any node starts
        monitor = ProgressMonitor(lock.domain_id, _duration(scenario, duration), show=progress)
        try:
            for name in sorted(scenario.nodes, key=START_ORDER.index):
                processes[name] = NodeProcess.start(
                    name, scenario.path, lock.domain_id, out_dir / "logs", overrides=overrides[name]
                )
            if on_started is not None:  # a hook for tests: the running processes by name, the domain
                on_started(processes, lock.domain_id)
            _supervise(processes, monitor, start + wall_timeout, result)
        except KeyboardInterrupt:
            result.failures["runner"] = "interrupted (SIGINT): nodes stopped, the bag closed"
        finally:
            result.real_time_factor = monitor.close()
            # The plant first, then its clients; the recorder last: it drains its queue before closing.
            for name in sorted(processes, key=STOP_ORDER.index):
                p = processes[name]
                result.exit_codes[name] = p.stop() if p.poll() is None else p.wait(1.0)
        if "runner" not in result.failures:
            for name, code in result.exit_codes.items():
                if code not in (0, None) and name not in result.failures:
                    result.failures[name] = f"exited with code {code}:\n{processes[name].last_lines()}"
    result.wall_time = time.monotonic() - start
    return result


def _supervise(processes: dict[str, NodeProcess], monitor: ProgressMonitor, deadline: float, result) -> None:
    """Until the plant exits: any other node that exits first is a failure, and so is the deadline."""
    plant = processes["plant"]
    while plant.poll() is None:
        dead = [p for p in processes.values() if p is not plant and p.poll() is not None]
        for p in dead:
            result.failures[p.name] = f"exited early with code {p.poll()}:\n{p.last_lines()}"
        if dead:
            return
        if time.monotonic() > deadline:
            result.failures["plant"] = "still running at the wall-clock deadline (--wall-timeout)"
            return
        monitor.poll(0.05)


def _duration(scenario: Scenario, duration: float | None) -> float:
    return float(duration if duration is not None else scenario.parameters["plant"].get("duration", 0.0))


class ProgressMonitor:
    """A progress bar on stderr from the run's /clock: simulated time, real-time factor."""

    def __init__(self, domain_id: int, duration: float, show: bool = True) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        self.duration, self.show = duration, show
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("ship_sim_progress", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.sim_time = 0.0
        self.last_wall = 0.0  # monotonic time the latest /clock arrived
        self.first: tuple[float, float] | None = None  # (wall, sim) at the first /clock
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.node.create_subscription(Clock, "/clock", self._on_clock, qos)
        self.last_print = 0.0

    def _on_clock(self, msg) -> None:
        self.sim_time = msg.clock.sec + msg.clock.nanosec * 1e-9
        self.last_wall = time.monotonic()
        if self.first is None:
            self.first = (self.last_wall, self.sim_time)

    def rate(self) -> float | None:
        """Simulated over wall time between the first and the latest /clock (not start-up, not shut-down)."""
        if self.first is None or self.last_wall - self.first[0] < 1e-3:
            return None
        return (self.sim_time - self.first[1]) / (self.last_wall - self.first[0])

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
        rtf = f"{rate:6.1f}x real time" if rate is not None else "waiting for /clock"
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
