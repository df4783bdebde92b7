"""Lockstep steps/s of the plant with an echo client, beside a bare rclpy ping-pong, in one run.

Both use two processes on the same private domain: the bench process answers, a child
process (the plant, or a bare echo node) drives.  Prints both rates and their ratio.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import rclpy
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from ship_bringup.processes import DomainLock, NodeProcess
from ship_graph.lifecycle import spin_until
from ship_graph.topics import (
    ALL_READER_QOS,
    CONTROL_WRENCH_TOPIC,
    DISTURBANCE_WRENCH_TOPIC,
    LATEST_READER_QOS,
    ODOM_TOPIC,
    WRITER_QOS,
)

STEPS = 3000


def echo_main() -> None:
    """The bare ping-pong peer: publish odom, wait for the answer, repeat STEPS times."""
    rclpy.init()
    node = Node("pingpong", namespace="/ship")
    executor = EventsExecutor()
    executor.add_node(node)
    pub = node.create_publisher(Odometry, ODOM_TOPIC, WRITER_QOS)
    answered = [0]
    node.create_subscription(
        WrenchStamped,
        CONTROL_WRENCH_TOPIC,
        lambda m: answered.__setitem__(0, answered[0] + 1),
        ALL_READER_QOS,
    )
    spin_until(
        executor,
        lambda: (
            node.count_publishers("/ship/" + CONTROL_WRENCH_TOPIC) > 0 and pub.get_subscription_count() > 0
        ),
        30.0,
    )
    time.sleep(0.5)
    msg = Odometry()
    for k in range(STEPS + 1):
        msg.header.stamp.nanosec = k
        pub.publish(msg)
        spin_until(executor, lambda k=k: answered[0] > k, 5.0)
    executor.shutdown(timeout_sec=1.0)
    rclpy.shutdown()


def measure(domain: int, child: list[str] | tuple[str, dict], answer_disturbance: bool) -> float:
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = Node("bench_client", namespace="/ship", context=context)
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    control = node.create_publisher(WrenchStamped, CONTROL_WRENCH_TOPIC, WRITER_QOS)
    disturbance = node.create_publisher(WrenchStamped, DISTURBANCE_WRENCH_TOPIC, WRITER_QOS)
    times: list[float] = []
    wrench = WrenchStamped()
    wrench.header.frame_id = "base_link_frd"

    def on_odom(msg: Odometry) -> None:
        times.append(time.perf_counter())
        wrench.header.stamp = msg.header.stamp
        control.publish(wrench)
        if answer_disturbance:
            disturbance.publish(wrench)

    node.create_subscription(Odometry, ODOM_TOPIC, on_odom, LATEST_READER_QOS)
    with tempfile.TemporaryDirectory() as tmp:
        if isinstance(child, tuple):
            name, params = child
            params_file = Path(tmp) / "p.yaml"
            params_file.write_text(
                "/**/plant:\n  ros__parameters:\n" + "".join(f"    {k}: {v}\n" for k, v in params.items())
            )
            proc = NodeProcess.start(name, params_file, domain, Path(tmp))
        else:
            proc = NodeProcess.start("pingpong", None, domain, Path(tmp), module=child[0])
        spin_until(executor, lambda: proc.poll() is not None, 120.0)
        proc.wait(5.0)
    executor.shutdown(timeout_sec=1.0)
    node.destroy_node()
    context.try_shutdown()
    # steady rate over the middle of the run (start-up and the end excluded)
    n = len(times)
    lo, hi = n // 10, n - n // 10
    return (hi - lo) / (times[hi - 1] - times[lo])


def main() -> None:
    here = str(Path(__file__).resolve().parent)  # the echo child imports this file
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [here, os.environ.get("PYTHONPATH")]))
    with DomainLock() as lock:
        pingpong = measure(lock.domain_id, ["bench_lockstep_echo"], answer_disturbance=False)
        plant = measure(
            lock.domain_id,
            ("plant", {"dt": 0.01, "duration": STEPS * 0.01}),
            answer_disturbance=True,
        )
    print(f"bare rclpy ping-pong, 2 processes:     {pingpong:8.0f} round trips/s")
    print(
        f"plant lockstep with an echo client:    {plant:8.0f} steps/s"
        f"  ({plant * 0.01:.1f}x real time at dt = 0.01 s)"
    )
    print(f"ratio plant / ping-pong:               {plant / pingpong:8.2f}")


if __name__ == "__main__":
    main()


# --- a run's life: start-up, stepping, shut-down, from outside -------------------------------

CLI = ["-m", "ship_bringup.cli", "run"]


def lifecycle(
    scenario: str = "paper_uncertain_compensated",
    duration: float = 2.0,
    extra: tuple[str, ...] = (),
    env: dict[str, str] | None = None,
) -> dict[str, float]:
    """One `ship-sim run SCENARIO --duration D --no-analyze` timed from outside, s after the start:

    first_clock (the first /clock heard), last_clock (the last one), exit (the runner's exit);
    shutdown = exit - last_clock.  A listener on the run's domain, up before the run starts,
    hears /clock (reliable, volatile: the plant's writer is transient local, so a late match
    still delivers the first one, at the time of the match).
    """
    import subprocess
    import sys

    from rosgraph_msgs.msg import Clock

    from ship_bringup.processes import PROFILE_ENV, fastdds_profile

    # the probe discovers as the run's nodes do (Fast DDS reads the profile at its first participant)
    if PROFILE_ENV not in os.environ and (profile := fastdds_profile()) is not None:
        os.environ[PROFILE_ENV] = profile
    with DomainLock() as lock:
        domain = lock.domain_id
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = Node("lifecycle_probe", context=context)
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    heard: list[tuple[float, int]] = []
    node.create_subscription(
        Clock,
        "/clock",
        lambda m: heard.append((time.monotonic(), m.clock.sec * 1_000_000_000 + m.clock.nanosec)),
        LATEST_READER_QOS,
    )
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, *CLI, scenario, "--duration", str(duration), "--no-analyze"]
        cmd += ["--out", str(Path(tmp) / "run"), "--domain-id", str(domain), *extra]
        start = time.monotonic()
        runner = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env={**os.environ, **(env or {})}
        )
        spin_until(executor, lambda: runner.poll() is not None, 600.0)
        exited = time.monotonic()
        output = runner.communicate()[0].decode(errors="replace")
    executor.shutdown(timeout_sec=1.0)
    node.destroy_node()
    context.try_shutdown()
    if runner.returncode != 0 or not heard:
        raise RuntimeError(f"run failed ({runner.returncode}): {output[-2000:]}")
    last = max(heard, key=lambda h: h[1])[0]
    return {
        "first_clock": heard[0][0] - start,
        "last_clock": last - start,
        "exit": exited - start,
        "shutdown": exited - last,
    }
