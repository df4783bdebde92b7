"""The performance report: every row measured in this one run, side by side (make bench).

Rows: the compiled kernels (model, RK4 step, Morison, wind) beside the numpy formulas they
replaced (bench/bench_kernels.py), their compile and cache-load times; control step and its
naive formulation; the whole graph's
lockstep rate (4 processes, and --compose) as a ratio to a bare two-process rclpy ping-pong
measured in the same run; a 2 s scenario's wall time, first /clock and shut-down from
outside; each node's start alone (CPU, wall, heavy imports: bench/bench_startup.py); with
BENCH_EXECUTORS=1 the executors per node; recorder throughput without loss;
analysis time per 10,000 messages.
"""

from __future__ import annotations

import os
import platform
import signal
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(HERE), os.environ.get("PYTHONPATH")]))

import bench_controller  # noqa: E402
import bench_controller_kernels  # noqa: E402
import bench_kernels  # noqa: E402
import bench_lockstep  # noqa: E402
import bench_startup  # noqa: E402

DT = 0.01


def model_rows() -> list[tuple[str, str]]:
    return bench_kernels.report_rows() + bench_controller_kernels.report_rows()


def control_rows() -> list[tuple[str, str]]:
    from ship_controller.constraints import CompiledConstraints
    from ship_controller.control_law import ConstrainedMotionController
    from ship_controller.uncertainty_control import UncertaintyCompensator
    from ship_plant.dynamics import ShipModel, make_state
    from ship_plant.vessel import load_vessel

    nominal = ShipModel(load_vessel())
    rng = np.random.default_rng(0)
    states = [
        make_state([3 + rng.normal(), 9 + rng.normal(), 0, 0.01, 0.01, 0.1], rng.normal(0, 0.1, 6))
        for _ in range(200)
    ]
    constraints = CompiledConstraints(bench_controller.CONSTRAINTS)
    fast = ConstrainedMotionController(nominal, constraints, UncertaintyCompensator(nominal.M))
    naive = bench_controller.NaiveController(nominal)
    fast_us = bench_controller.time_steps(lambda x, t: fast.step(x, t).total, states * 10, DT)
    naive_us = bench_controller.time_steps(naive.step, states, DT)
    return [
        ("control step Q^c + Q^u (compiled)", f"{fast_us:.1f} µs"),
        (
            "same step, naive (sympy subs, sqrtm each call)",
            f"{naive_us:.0f} µs ({naive_us / fast_us:.0f}x slower)",
        ),
    ]


GRAPH_GOAL = 0.5  # graph steps/s over ping-pong round trips/s (issue 13)
WALL_GOAL_S = 4.0  # a 2 s scenario end to end, no analysis
FIRST_CLOCK_GOAL_S = 1.5
SHUTDOWN_GOAL_S = 1.0


def _median(values):
    return float(np.median(values))


# name: (run(compose=...), label)
COMPOSE_VARIANTS = {
    "processes": (False, "4 processes"),
    "composed": (True, "--compose: plant, controller, disturbance in 1 process, recorder apart"),
    "all": ("all", "--compose all: 1 process"),
}


def graph_rows(out: Path, repeats: int = 3) -> tuple[list[tuple[str, str]], Path]:
    """The compensated river scenario with recorder, with and without --compose, each as a ratio to
    the bare ping-pong measured in the same run (interleaved, medians of repeats)."""
    from ship_bringup.processes import DomainLock
    from ship_bringup.runner import run
    from ship_bringup.scenario import load_scenario

    scenario = load_scenario("paper_uncertain_compensated")
    rates: dict[str, list[float]] = {"pingpong": []} | {name: [] for name in COMPOSE_VARIANTS}
    bag = None
    for k in range(repeats):
        with DomainLock() as lock:
            rates["pingpong"].append(
                bench_lockstep.measure(lock.domain_id, ["bench_lockstep_echo"], answer_disturbance=False)
            )
        for name, (compose, _) in COMPOSE_VARIANTS.items():
            folder = out / f"graph_{name}_{k}"
            result = run(scenario, folder, duration=30.0, compose=compose)
            if not result.ok:
                raise SystemExit(f"the graph run ({name}) failed: {result.failures}")
            rates[name].append(result.real_time_factor / DT)
            bag = folder / "bag"
    pingpong = _median(rates["pingpong"])
    rows = [("bare rclpy ping-pong, two processes", f"{pingpong:.0f} round trips/s")]
    for name, (_, label) in COMPOSE_VARIANTS.items():
        steps = _median(rates[name])
        ratio = steps / pingpong
        met = "met" if ratio >= GRAPH_GOAL else "not met"
        rows.append(
            (
                f"whole graph with recorder, compensated river, {label}",
                f"{steps:.0f} steps/s = {steps * DT:.1f}x real time; {ratio:.2f} x ping-pong "
                f"(goal >= {GRAPH_GOAL}: {met})",
            )
        )
    return rows, bag


def lifecycle_rows(repeats: int = 3) -> list[tuple[str, str]]:
    """`ship-sim run` of a 2 s scenario (no analysis) from outside: wall, first /clock, shut-down."""
    options = {"processes": (), "composed": ("--compose",), "all": ("--compose", "all")}
    figures: dict[str, list[dict[str, float]]] = {name: [] for name in options}
    for _ in range(repeats):
        for name, extra in options.items():
            figures[name].append(bench_lockstep.lifecycle(extra=extra))
    rows = []
    for name, extra in options.items():
        label = " " + " ".join(extra) if extra else ""
        wall = _median([f["exit"] for f in figures[name]])
        first = _median([f["first_clock"] for f in figures[name]])
        down = _median([f["shutdown"] for f in figures[name]])
        goal = lambda v, g: "met" if v <= g else "not met"  # noqa: E731
        rows += [
            (
                f"ship-sim run{label}, 2 s scenario, no analysis: wall",
                f"{wall:.1f} s (goal <= {WALL_GOAL_S:g} s: {goal(wall, WALL_GOAL_S)})",
            ),
            (
                f"ship-sim run{label}: start to the first /clock",
                f"{first:.2f} s (goal <= {FIRST_CLOCK_GOAL_S:g} s: {goal(first, FIRST_CLOCK_GOAL_S)})",
            ),
            (
                f"ship-sim run{label}: last /clock to exit (shut-down)",
                f"{down:.2f} s (goal <= {SHUTDOWN_GOAL_S:g} s: {goal(down, SHUTDOWN_GOAL_S)})",
            ),
        ]
    return rows


def executor_rows(out: Path, repeats: int = 2) -> list[tuple[str, str]]:
    """The graph's steps/s with every node on an EventsExecutor, on a SingleThreadedExecutor, and
    with one node at a time on the SingleThreadedExecutor (SHIP_SIM_EXECUTOR[_NODE])."""
    from ship_bringup.runner import run
    from ship_bringup.scenario import load_scenario

    scenario = load_scenario("paper_uncertain_compensated")
    variants = {
        "all EventsExecutor": {"SHIP_SIM_EXECUTOR": "events"},
        "all SingleThreadedExecutor": {"SHIP_SIM_EXECUTOR": "single"},
    } | {f"{n} SingleThreaded, others Events": {f"SHIP_SIM_EXECUTOR_{n.upper()}": "single"} for n in NODES}
    rates: dict[str, list[float]] = {v: [] for v in variants}
    keys = ["SHIP_SIM_EXECUTOR"] + [f"SHIP_SIM_EXECUTOR_{n.upper()}" for n in NODES]
    for k in range(repeats):
        for name, env in variants.items():
            saved = {key: os.environ.pop(key, None) for key in keys}
            os.environ.update(env)
            try:
                result = run(scenario, out / f"executor_{k}_{len(rates[name])}_{hash(name)}", duration=20.0)
            finally:
                for key in keys:
                    os.environ.pop(key, None)
                    if saved[key] is not None:
                        os.environ[key] = saved[key]
            if not result.ok:
                raise SystemExit(f"the graph run ({name}) failed: {result.failures}")
            rates[name].append(result.real_time_factor / DT)
    return [(f"executors: {name}", f"{_median(r):.0f} steps/s") for name, r in rates.items()]


NODES = ("plant", "controller", "disturbance", "recorder")


def recorder_rows(out: Path, messages: int = 10_000) -> list[tuple[str, str]]:
    import rclpy
    from rclpy.duration import Duration
    from rosbags.highlevel import AnyReader

    from ship_bringup.processes import DomainLock, NodeProcess
    from ship_graph.messages import make_wrench, ns_to_stamp
    from ship_graph.topics import CONTROL_WRENCH_TOPIC, WRITER_QOS

    with DomainLock() as lock:
        params = out / "recorder.yaml"
        params.write_text(
            "/**/recorder:\n  ros__parameters:\n    clients: [controller]\n"
            f"    output_dir: {out / 'recorder_bag'}\n"
        )
        recorder = NodeProcess.start("recorder", params, lock.domain_id, out / "logs")
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=lock.domain_id)
        node = rclpy.create_node("blaster", namespace="/ship", context=context)
        from geometry_msgs.msg import WrenchStamped

        pub = node.create_publisher(WrenchStamped, CONTROL_WRENCH_TOPIC, WRITER_QOS)
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(0.5)
        tau = np.arange(6.0)
        start = time.perf_counter()
        for k in range(messages):
            pub.publish(make_wrench(tau, ns_to_stamp(k * 10_000_000)))
        acked = pub.wait_for_all_acked(Duration(seconds=60))
        elapsed = time.perf_counter() - start
        recorder.popen.send_signal(signal.SIGINT)
        recorder.wait(30)
        node.destroy_node()
        context.try_shutdown()
    with AnyReader([out / "recorder_bag"]) as reader:
        recorded = sum(c.msgcount for c in reader.connections if c.topic == "/ship/control/wrench")
    lost = messages - recorded
    return [
        (
            "recorder, a burst of 10,000 WrenchStamped",
            f"{messages / elapsed:.0f} msg/s acknowledged, {lost} lost{'' if acked else ' (ack timeout)'}",
        )
    ]


def analysis_rows(bag: Path) -> list[tuple[str, str]]:
    from ship_analysis.analysis import metrics, plot_runs, read_bag

    start = time.perf_counter()
    run = read_bag(bag)
    metrics(run)
    read_s = time.perf_counter() - start
    count = sum(run.counts.values())
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        plot_runs([run], Path(tmp))
        plot_s = time.perf_counter() - start
    per = 10_000 / count
    return [
        ("analysis: read bag + metrics", f"{read_s * per:.2f} s per 10,000 messages ({count} in the bag)"),
        ("analysis: the six figures", f"{plot_s:.2f} s per run"),
    ]


def main() -> None:
    from ship_bringup.processes import PROFILE_ENV, fastdds_profile

    # Fast DDS reads its profile at a process's first participant: set before any (the ping-pong's
    # probe), so this process's listeners discover the runs as their nodes do.  Without it the
    # lifecycle probe once heard no /clock of a 2 s run (Fast DDS's default 3 s announcements).
    if PROFILE_ENV not in os.environ and (profile := fastdds_profile()) is not None:
        os.environ[PROFILE_ENV] = profile
    rows: list[tuple[str, str]] = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        rows += model_rows()
        rows += control_rows()
        graph, bag = graph_rows(out)
        rows += graph
        rows += lifecycle_rows()
        rows += bench_startup.report_rows()
        if os.environ.get("BENCH_EXECUTORS"):
            rows += executor_rows(out)
        rows += recorder_rows(out)
        rows += analysis_rows(bag)
    print(
        f"machine: {os.cpu_count()} cores, {platform.processor() or platform.machine()}, "
        f"Python {platform.python_version()}"
    )
    width = max(len(r[0]) for r in rows)
    print(f"| {'figure':{width}s} | value |")
    print(f"| {'-' * width} | --- |")
    for name, value in rows:
        print(f"| {name:{width}s} | {value} |")


if __name__ == "__main__":
    main()
