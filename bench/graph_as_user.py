"""The graph's speed as a user sees it: `ship-sim run` from a shell, /clock counted outside.

    .venv/bin/python bench/graph_as_user.py [--rounds 3] [--duration 20] [--profile]

Each round, interleaved on the same machine: the bare two-process rclpy ping-pong
(bench_lockstep.measure), then `ship-sim run paper_uncertain_compensated --duration D
--no-analyze` as a child process, as a shell starts it (the default scenario as shipped:
four processes, recorder on), with and without --compose.  A plain rclpy node on the run's
domain, up before the run starts, counts /clock: the rate is the simulated time that
advanced over the middle 80 % of the /clock heard, over the wall time that took, in steps
of dt = 0.01 s.  (This listener is a reader of /clock the plant publishes to, as the
runner's own progress listener and the recorder are: it is counted as a user counts.)

--profile: one more run (60 s simulated at least), with py-spy recording each node process
(the runner's children) for 8 s of its stepping (py-spy pauses a process to read its stack,
250 times a second: that run's rate is lower), and a table per process of where its samples went: waiting
(py-spy saw the thread idle), messaging (rclpy publish/take, message classes), the
executor (rclpy's executor Python), numerics (numba kernels, numpy), the project's own
per-step Python, and recording (the recorder's decoding and writing).
"""

from __future__ import annotations

import argparse
import collections
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(HERE), os.environ.get("PYTHONPATH")]))

import bench_lockstep  # noqa: E402

SCENARIO = "paper_uncertain_compensated"
DT_NS = 10_000_000
NODES = ("plant", "controller", "disturbance", "recorder")
PY_SPY = Path(sys.executable).parent / "py-spy"


def outside_run(duration: float, extra: tuple[str, ...] = (), profile_s: float = 0.0) -> dict:
    """One `ship-sim run` as a child process, /clock counted by a node of this process.

    Returns steps_per_s (steady, from /clock), first_clock_s, wall_s, and with profile_s the
    py-spy samples of each node process ({node: Counter of categories})."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rosgraph_msgs.msg import Clock

    from ship_bringup.processes import DomainLock
    from ship_graph.lifecycle import spin_until
    from ship_graph.topics import LATEST_READER_QOS

    with DomainLock() as lock:
        domain = lock.domain_id
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node("clock_counter", context=context)
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    heard: list[tuple[float, int]] = []
    node.create_subscription(
        Clock,
        "/clock",
        lambda m: heard.append((time.monotonic(), m.clock.sec * 1_000_000_000 + m.clock.nanosec)),
        LATEST_READER_QOS,
    )
    profiles: dict[str, collections.Counter] = {}
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "ship_bringup.cli", "run", SCENARIO, "--duration", str(duration)]
        cmd += ["--no-analyze", "--out", str(Path(tmp) / "run"), "--domain-id", str(domain), *extra]
        start = time.monotonic()
        runner = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        spies = []
        if profile_s:
            # py-spy once the nodes step (the first /clock), for profile_s of the run
            spin_until(executor, lambda: bool(heard) or runner.poll() is not None, 120.0)
            spies = [(name, pid, _spy(pid, profile_s, Path(tmp))) for name, pid in _node_pids(runner.pid)]
        spin_until(executor, lambda: runner.poll() is not None, 600.0)
        wall = time.monotonic() - start
        output = runner.communicate()[0].decode(errors="replace")
        for name, pid, (spy, out) in spies:
            spy.wait(60)
            profiles[name] = categorise(out)
            if not profiles[name]:
                print(
                    f"py-spy of {name}: {(Path(tmp) / f'spy_{pid}.log').read_text()[-500:]}", file=sys.stderr
                )
    executor.shutdown(timeout_sec=1.0)
    node.destroy_node()
    context.try_shutdown()
    if runner.returncode != 0 or len(heard) < 10:
        raise SystemExit(f"the run failed ({runner.returncode}): {output[-2000:]}")
    heard.sort()
    lo, hi = heard[len(heard) // 10], heard[len(heard) - 1 - len(heard) // 10]
    reported = re.search(r"real-time factor ([0-9.]+)", output)
    return {
        "steps_per_s": (hi[1] - lo[1]) / DT_NS / (hi[0] - lo[0]),
        # the run's own figure (its progress listener's /clock, first to last): x real time
        "runner_steps_per_s": float(reported.group(1)) * 1e9 / DT_NS if reported else float("nan"),
        "first_clock_s": heard[0][0] - start,
        "wall_s": wall,
        "profiles": profiles,
    }


def _node_pids(runner_pid: int) -> list[tuple[str, int]]:
    """The runner's node processes (its children: forked and adopted, or started) by module."""
    found = []
    for child in Path(f"/proc/{runner_pid}/task/{runner_pid}/children").read_text().split():
        cmdline = Path(f"/proc/{child}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        for name in NODES + ("container",):
            if f".{name}_node " in cmdline or f"ship_bringup.{name} " in cmdline:
                found.append((name, int(child)))
    return found


def _spy(pid: int, seconds: float, folder: Path):
    out = folder / f"spy_{pid}.txt"
    cmd = [
        str(PY_SPY),
        "record",
        "-p",
        str(pid),
        "-d",
        str(round(seconds)),
        "-r",
        "250",
        "-f",
        "raw",
        "-o",
        str(out),
    ]
    cmd += ["--idle", "--native"]
    log = open(folder / f"spy_{pid}.log", "w")  # noqa: SIM115 (py-spy's own messages, shown on failure)
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT), out


# Where a sample's time went, from its stack with native frames (py-spy --native --idle),
# the first rule that matches from the leaf up: a thread blocked in a wait is waiting;
# Fast DDS, rmw, rcl and rclpy's message code are messaging; rclpy's executor Python is the
# executor (its wake-ups); numba, numpy and the kernels numerics; the recorder's rosbags and
# mcap recording; the rest, in the project's own modules, its per-step Python.
WAITS = ("pthread_cond_timedwait", "pthread_cond_wait", "epoll_wait", "sem_timedwait", "sem_wait", "futex")
WAITS += ("nanosleep", "clock_nanosleep", "__poll", "select", "wait_for_ready_callbacks")
MESSAGING = ("eprosima", "rmw_", "rcl_publish", "rcl_take", "rclpy/publisher.py", "rclpy/subscription.py")
MESSAGING += ("/msg/_", "serialize", "SharedMem", "rosidl")
CATEGORIES = ("waiting", "messaging", "executor", "numerics", "recording", "project Python", "other")


def category(stack: list[str]) -> str:
    for frame in reversed(stack):
        if frame.startswith(WAITS):
            return "waiting"
        if any(m in frame for m in MESSAGING):
            return "messaging"
        if "rclpy/executors.py" in frame or "EventsExecutor" in frame:
            return "executor"
        if any(m in frame for m in ("numba/", "numpy/", "_kernel", "rk4_step", "scipy/")):
            return "numerics"
        if any(m in frame for m in ("mcap/", "rosbags/", "deserialize_cdr")):
            return "recording"
        if "(ship_" in frame:
            return "project Python"
    return "other"


def categorise(raw: Path) -> collections.Counter:
    """py-spy's raw (collapsed) stacks, one line per stack and its sample count."""
    counts: collections.Counter = collections.Counter()
    if raw.exists():
        for line in raw.read_text().splitlines():
            stack, _, n = line.rpartition(" ")
            counts[category([f for f in stack.split(";") if f])] += int(n)
    return counts


def main() -> None:
    from ship_bringup.processes import PROFILE_ENV, fastdds_profile

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()
    if PROFILE_ENV not in os.environ and (profile := fastdds_profile()) is not None:
        os.environ[PROFILE_ENV] = profile  # the counter discovers as the run's nodes do
    variants = {"4 processes": (), "--compose": ("--compose",)}
    rates: dict[str, list[float]] = {"ping-pong": []} | {v: [] for v in variants}
    firsts: dict[str, list[float]] = {v: [] for v in variants}
    reported: dict[str, list[float]] = {v: [] for v in variants}
    for _ in range(args.rounds):
        from ship_bringup.processes import DomainLock

        with DomainLock() as lock:
            rates["ping-pong"].append(bench_lockstep.measure(lock.domain_id, ["bench_lockstep_echo"], False))
        for name, extra in variants.items():
            result = outside_run(args.duration, extra)
            rates[name].append(result["steps_per_s"])
            firsts[name].append(result["first_clock_s"])
            reported[name].append(result["runner_steps_per_s"])
    run = f"ship-sim run {SCENARIO} --duration {args.duration:g} --no-analyze"
    print(f"{run}, from a shell, /clock counted outside")
    print(f"bare rclpy ping-pong, 2 processes: {_spread(rates['ping-pong'])} round trips/s")
    for name in variants:
        ratios = [s / p for s, p in zip(rates[name], rates["ping-pong"], strict=True)]
        print(
            f"{name}: {_spread(rates[name])} steps/s; x ping-pong of the same round {_spread(ratios, '.2f')};"
            f" first /clock {_spread(firsts[name], '.2f')} s; the run's own progress figure"
            f" {_spread(reported[name])} steps/s"
        )
    if args.profile:
        # long enough that the nodes step for all of py-spy's 8 s (it writes nothing for a
        # process that ends first)
        result = outside_run(max(args.duration, 60.0), profile_s=8.0)
        rate = result["steps_per_s"]
        print(f"\nprofile (py-spy, 8 s of stepping, {rate:.0f} steps/s in that run): % of samples")
        print("| process | " + " | ".join(CATEGORIES) + " |")
        print("| --- |" + " ---: |" * len(CATEGORIES))
        for name in NODES:
            counts = result["profiles"].get(name, collections.Counter())
            total = sum(counts.values()) or 1
            print(f"| {name} | " + " | ".join(f"{100 * counts[c] / total:.0f}" for c in CATEGORIES) + " |")


def _spread(values: list[float], fmt: str = ".0f") -> str:
    return f"{np.median(values):{fmt}} ({min(values):{fmt}}-{max(values):{fmt}})"


if __name__ == "__main__":
    main()
