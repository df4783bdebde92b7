"""ship-sim end to end over DDS: processes, the bag, the metrics, an interrupted run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest
import rclpy
import yaml
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader

from ship_analysis.analysis import metrics, read_bag
from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario
from ship_graph.topics import ACCEPTED_WRENCHES_TOPIC
from ship_recorder.run_topics import PUBLISHED_BY, resolve

# the topics of the plant and its clients (a scenario without sensors and estimator)
LOCKSTEP_TOPICS = {
    resolve(t): msgtype
    for node in ("plant", "controller", "disturbance")
    for t, msgtype in PUBLISHED_BY[node].items()
    if t not in ("/diagnostics", ACCEPTED_WRENCHES_TOPIC)  # those two: once a simulated second
}


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_short_scenario_end_to_end_records_every_step(tmp_path, storage):
    scenario = load_scenario("paper_uncertain_compensated")
    result = run(scenario, tmp_path / "run", duration=2.0, extra_overrides={"recorder": {"storage": storage}})
    assert result.ok, result.failures
    bag = tmp_path / "run" / "bag"
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["storage_identifier"] == storage and metadata["version"] == 9
    with Reader(bag) as reader:
        topics = {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
        for topic, msgtype in LOCKSTEP_TOPICS.items():  # published equals recorded: one per step, 0 .. 2 s
            assert topics[topic] == (msgtype, 201), topic
        assert sum(1 for _ in reader.messages()) == sum(n for _, n in topics.values())
    # the plant's /diagnostics at t = 0 and 1 s, and its final one at 2 s, sent once; the wrenches
    # it accepted at 1 s (steps 0 .. 0.99 s) and at its end (1 .. 1.99 s), one row per step and input;
    # the analysis adds the clients' answers to the last odometry (2 s), as the engine records them
    data = read_bag(bag)
    assert [len(data.wrenches[w].t) for w in ("control/wrench", "disturbance/wrench")] == [201, 201]
    assert topics[resolve(ACCEPTED_WRENCHES_TOPIC)][1] == 2
    with AnyReader([bag]) as reader:
        diagnostics = [
            reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages() if c.topic == "/diagnostics"
        ]
    plant_stamps = [d.header.stamp.sec for d in diagnostics if "plant" in d.status[0].name]
    assert plant_stamps == [0, 1, 2]


@pytest.fixture(scope="module")
def paper_runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    runs = {}
    for name in ("paper_nominal", "paper_uncertain_uncompensated", "paper_uncertain_compensated"):
        result = run(load_scenario(name), out / name, duration=30.0)
        assert result.ok, result.failures
        runs[name] = metrics(read_bag(out / name / "bag"))
    return runs


def test_nominal_run_meets_the_controller_bounds(paper_runs):
    nominal = paper_runs["paper_nominal"]
    assert nominal["path_error"]["late_max_abs"] < 1e-6
    assert nominal["roll_error"]["late_max_abs"] < 1e-8


def test_compensated_run_beats_the_uncompensated_one(paper_runs):
    with_qu, without = paper_runs["paper_uncertain_compensated"], paper_runs["paper_uncertain_uncompensated"]
    for constraint in ("path_error", "roll_error"):
        assert with_qu[constraint]["late_max_abs"] * 10 < without[constraint]["late_max_abs"], constraint
    assert with_qu["path_error"]["late_max_abs"] < 1e-3
    json.dumps(with_qu)  # metrics are plain JSON


def test_sigint_mid_run_leaves_a_readable_bag(tmp_path):
    out = tmp_path / "interrupted"
    runner = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "ship_bringup.cli",
            "run",
            "paper_uncertain_compensated",
            "--duration",
            "600",
            "--out",
            str(out),
            "--no-analyze",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        log = out / "logs" / "recorder.log"
        while time.monotonic() < deadline and not (log.exists() and "recording" in log.read_text()):
            time.sleep(0.1)
        time.sleep(3.0)  # let it record for a while
        runner.send_signal(signal.SIGINT)
        output, _ = runner.communicate(timeout=60)
    finally:
        if runner.poll() is None:
            os.killpg(runner.pid, signal.SIGKILL)
    assert runner.returncode != 0, output
    assert "interrupted" in output
    with Reader(out / "bag") as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        read = sum(1 for _ in reader.messages())
    assert counts["/ship/odom"] > 10
    assert read == sum(counts.values())
    # everything the plant stepped through is there: every odom but the last was answered
    assert abs(counts["/ship/control/wrench"] - counts["/ship/odom"]) <= 1


def test_the_shells_ros_domain_id_is_the_runs_and_a_second_process_hears_it(tmp_path):
    # export ROS_DOMAIN_ID=N; ship-sim run ...: the run is on N, as every ROS tool would be,
    # and says so first; a plain rclpy listener on N (default QoS) hears the ship.
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor

    from ship_bringup.processes import DomainLock

    with DomainLock() as lock:  # a free domain, released for the run to take
        domain = lock.domain_id
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    heard = []
    try:
        node = rclpy.create_node("second_terminal", context=context)
        node.create_subscription(Odometry, "/ship/odom", heard.append, 10)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        cmd = [sys.executable, "-m", "ship_bringup.cli", "run", "plant_only", "--duration", "3"]
        process = subprocess.Popen(
            [*cmd, "--realtime", "--no-analyze", "--out", str(tmp_path / "run")],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        deadline = time.monotonic() + 60
        while process.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        out, err = process.communicate(timeout=30)
    finally:
        context.try_shutdown()
    assert process.returncode == 0, err[-2000:]
    assert (
        out.splitlines()[0] == f"ship-sim: plant_only on ROS_DOMAIN_ID {domain} (the shell's ROS_DOMAIN_ID)"
    )
    assert len(heard) > 50, len(heard)  # 3 s at 100 Hz in real time, heard from the start or near it


def test_a_bad_or_busy_shell_ros_domain_id_is_one_line_naming_it(tmp_path):
    cmd = [sys.executable, "-m", "ship_bringup.cli", "run", "plant_only", "--duration", "0.1"]
    bad = subprocess.run(
        [*cmd, "--out", str(tmp_path / "a")],
        env=dict(os.environ, ROS_DOMAIN_ID="ship"),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2 and bad.stderr.strip().splitlines() == [
        "ship-sim: ROS_DOMAIN_ID='ship' (the shell's): not an integer 0-232; unset it for a free domain"
    ]
    from ship_bringup.processes import DomainLock

    with DomainLock() as lock:  # held, as another run would hold it
        busy = subprocess.run(
            [*cmd, "--out", str(tmp_path / "b")],
            env=dict(os.environ, ROS_DOMAIN_ID=str(lock.domain_id)),
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert busy.returncode == 2, busy.stderr
    assert (
        f"ROS_DOMAIN_ID={lock.domain_id} (the shell's): ROS_DOMAIN_ID {lock.domain_id} is in use"
        in busy.stderr
    )
    assert "unset ROS_DOMAIN_ID" in busy.stderr and not (tmp_path / "b").exists()


def test_sigterm_during_the_analysis_says_what_it_skipped(tmp_path):
    out = tmp_path / "run"
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "ship_bringup.cli",
            "run",
            "paper_nominal",
            "--duration",
            "1",
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 90
        line = ""
        # "... N s wall" is printed once the run ended, before the analysis (the real-time factor
        # after it only if the progress listener heard two /diagnostics: not always in 1 s)
        while not line.rstrip().endswith(" s wall") and time.monotonic() < deadline:
            line = process.stdout.readline()
            assert line or process.poll() is None, "ship-sim ended before its analysis"
        time.sleep(0.2)  # into the analysis (reading the bag, matplotlib: seconds)
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 143, err[-2000:]
    assert err.strip().splitlines()[-1] == (
        "ship-sim: interrupted (SIGTERM) outside a run's nodes: the analysis skipped (metrics.json and "
        f"figures): ship-sim analyze {out / 'bag'}; a bag, if any, is closed"
    )
    assert "Traceback" not in err
    assert (out / "bag" / "metadata.yaml").exists()  # the bag is whole


def test_the_real_time_factor_comes_from_the_plants_last_diagnostics(domain_id):
    # The progress listener may match the plant after step 0's /diagnostics: a run of a simulated
    # second then left it only the last one, and no figure.  The plant's last one has its own
    # wall time from step 0 to its end.
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from ship_bringup.runner import ProgressMonitor
    from ship_graph.messages import ns_to_stamp

    monitor = ProgressMonitor(domain_id, 1.0, show=False)
    try:
        status = DiagnosticStatus(name="/ship/plant: simulation", hardware_id="ship_plant")
        last = DiagnosticArray(status=[status])
        status.values = [
            KeyValue(key="exit_code", value="0"),
            KeyValue(key="stepping_wall_s", value="0.125000"),
        ]
        last.header.stamp = ns_to_stamp(1_000_000_000)
        monitor._on_diagnostics(last)
        assert monitor.final and monitor.rate() == 8.0
    finally:
        monitor.close()
