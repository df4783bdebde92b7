"""ship-sim end to end over DDS: processes, the bag, the metrics, an interrupted run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest
import yaml
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader

from ship_analysis.analysis import metrics, read_bag
from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario
from ship_recorder.run_topics import TOPIC_TYPES, resolve

LOCKSTEP_TOPICS = {resolve(t): msgtype for t, msgtype in TOPIC_TYPES.items() if t != "/diagnostics"}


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
    # the plant's /diagnostics at t = 0 and 1 s, and its final one at 2 s, sent once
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
