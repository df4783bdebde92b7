"""Faults over DDS: a dead controller, bad wrenches, bad scenarios, runs side by side."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
from lockstep_client import LockstepClient, when_clock_passes
from rosbags.highlevel import AnyReader

from ship_bringup.runner import run
from ship_bringup.scenario import ScenarioError, load_scenario
from ship_graph.messages import make_wrench

SCENARIO = load_scenario("paper_uncertain_compensated")


def test_killed_controller_is_reported_and_the_bag_kept(tmp_path):
    def kill_later(processes, domain_id):  # when the run's /clock passes 1 s of simulated time
        when_clock_passes(domain_id, 1, lambda _node, _executor: processes["controller"].popen.kill())

    result = run(SCENARIO, tmp_path / "run", duration=600.0, on_started=kill_later)
    assert not result.ok and "controller" in result.failures
    assert "exited early with code -9" in result.failures["controller"]
    with AnyReader([tmp_path / "run" / "bag"]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert sum(1 for _ in reader.messages()) == sum(counts.values())
    assert counts["/ship/odom"] > 20


def test_restarted_controller_is_picked_up_under_the_hold_policy(ros_context, start_node):
    client = LockstepClient(ros_context, control=None, disturbance=None)
    try:
        controller = start_node("controller", {})
        plant = start_node(
            "plant",
            {
                "dt": 0.01,
                "duration": 600.0,
                "required_inputs": ["control"],
                "observers": 1,
                "input_timeout": 0.2,
                "timeout_policy": "hold",
                "max_missing_steps": 0,  # hold on for as long as the controller is down
                "extra_input_publishers": "warn",  # the killed one stays matched until its lease ends
            },
        )
        assert client.spin_until(lambda: len(client.odom) > 100, 30.0), plant.last_lines()
        controller.popen.kill()
        controller.wait(5.0)
        client.spin_for(1.5)  # the plant holds the last wrench, stepping every input_timeout
        during = len(client.odom)
        client.spin_for(1.0)
        held_rate = len(client.odom) - during
        assert 1 <= held_rate <= 10  # about one step per input_timeout = 0.2 s
        assert "no wrench on /ship/control/wrench within 0.2 s, policy 'hold'" in plant.last_lines(50)
        start_node("controller", {})
        assert client.spin_until(lambda: len(client.odom) > during + held_rate + 500, 30.0)
        assert plant.poll() is None
    finally:
        client.close()


BAD_KINDS = (
    ("value", math.nan),
    ("value", math.inf),
    ("value", -math.inf),
    ("value", 1e20),
    ("frame", ""),
    ("frame", "world_ned"),
    ("frame", "base_link"),
    ("stamp", 1),
    ("stamp", 10_000_000),
    ("stamp", 3_000_000_000),
)


def bad_wrench(kind: str, value, component: int, good: np.ndarray, stamp):
    wrench = make_wrench(good, stamp)
    if kind == "value":
        vector = (wrench.wrench.force, wrench.wrench.torque)[component // 3]
        setattr(vector, "xyz"[component % 3], value)
    elif kind == "frame":
        wrench.header.frame_id = value
    else:  # a stamp that matches no step: later than the awaited one
        total = stamp.sec * 1_000_000_000 + stamp.nanosec + value
        wrench.header.stamp.sec, wrench.header.stamp.nanosec = divmod(total, 1_000_000_000)
    return wrench


@pytest.mark.parametrize("seed", [0, 1])
def test_bad_wrenches_among_good_ones_are_all_rejected_and_none_good_lost(ros_context, start_node, seed):
    rng = np.random.default_rng(seed)
    steps = 20
    # per step: up to 4 bad wrenches of random kinds, then the good one
    schedule = [
        [BAD_KINDS[i] + (int(rng.integers(6)),) for i in rng.integers(len(BAD_KINDS), size=rng.integers(5))]
        for _ in range(steps)
    ]
    good = np.array([1e3, 0, 0, 0, 0, 0])

    def answer(odom):
        k = round((odom.header.stamp.sec * 1e9 + odom.header.stamp.nanosec) / 5e7)
        bad = [bad_wrench(*entry, good, odom.header.stamp) for entry in (schedule[k] if k < steps else [])]
        return [*bad, make_wrench(good, odom.header.stamp)]

    client = LockstepClient(ros_context, control=answer, disturbance=None)
    try:
        plant = start_node(
            "plant", {"dt": 0.05, "duration": 1.0, "required_inputs": ["control"], "input_timeout": 5.0}
        )
        assert client.spin_until(lambda: plant.poll() is not None, 60.0), plant.last_lines()
        client.spin_for(0.3)
        assert plant.wait(5.0) == 0
    finally:
        client.close()
    final = client.last_diagnostics()
    assert final["control_missing"] == "0"
    assert final["control_accepted"] == str(steps)
    assert final["control_rejected"] == str(sum(len(s) for s in schedule))
    assert sum(len(s) for s in schedule) > 10


@pytest.mark.parametrize(
    "edit,message",
    [
        (("    dt: 0.01", "    dtt: 0.01"), "node 'plant': unknown parameter(s) dtt"),
        (("    dt: 0.01", "    dt: 1"), "parameter 'dt' to '1' of type 'INTEGER', expecting type 'DOUBLE'"),
        (("    dt: 0.01", "    dt: 5.0"), "Parameter dt out of range"),
        (('"x**2 - y"', '"x**2 - yy"'), "node 'controller': constraint 'path': unknown symbol(s) yy"),
        (("seed: 1", "seed: -3"), "node 'disturbance'"),
        (("mode: jonswap", "mode: tsunami"), "parameter 'waves.mode': 'tsunami' is not one of"),
    ],
)
def test_malformed_scenario_fails_before_any_node_starts(tmp_path, edit, message):
    text = SCENARIO.path.read_text()
    assert edit[0] in text
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(ScenarioError) as failure:
        run(load_scenario(str(path)), tmp_path / "run", duration=1.0)
    assert str(path) in str(failure.value) and message in str(failure.value)
    assert not (tmp_path / "run" / "logs").exists()  # no node process was started


def test_missing_scenario_file_is_named(tmp_path):
    with pytest.raises(ScenarioError, match="nope.yaml: cannot read it"):
        load_scenario(str(tmp_path / "nope.yaml"))


def _plain(value):
    """A decoded rosbags message as nested tuples, so two bags compare with ==."""
    if hasattr(value, "__dataclass_fields__"):
        return tuple(_plain(getattr(value, f)) for f in value.__dataclass_fields__)
    if isinstance(value, np.ndarray):
        return tuple(value.tolist())
    if isinstance(value, list | tuple):
        return tuple(_plain(v) for v in value)
    return value


def _messages(bag):
    """Every message of the bag, decoded (rclpy leaves CDR padding uninitialised: never compare bytes)."""
    with AnyReader([bag]) as reader:
        return sorted(
            (connection.topic, timestamp, _plain(reader.deserialize(raw, connection.msgtype)))
            for connection, timestamp, raw in reader.messages()
        )


def test_two_runs_at_once_do_not_see_each_other(tmp_path):
    alone = run(SCENARIO, tmp_path / "alone", duration=3.0)
    assert alone.ok, alone.failures
    results = {}
    threads = [
        threading.Thread(target=lambda n=n: results.__setitem__(n, run(SCENARIO, tmp_path / n, duration=3.0)))
        for n in ("a", "b")
    ]
    for t in threads:
        t.start()
        time.sleep(0.2)
    for t in threads:
        t.join(120)
    assert results["a"].ok and results["b"].ok, (results["a"].failures, results["b"].failures)
    assert results["a"].domain_id != results["b"].domain_id
    # the simulation, message for message; /diagnostics is status (matched-publisher counts,
    # when a node's first report reached the recorder), not simulation output
    reference = [m for m in _messages(tmp_path / "alone" / "bag") if m[0] != "/diagnostics"]
    assert sum(1 for topic, _, _ in reference if topic == "/ship/odom") == 301
    for name in ("a", "b"):
        messages = _messages(tmp_path / name / "bag")
        assert [m for m in messages if m[0] != "/diagnostics"] == reference, name
        assert any(m[0] == "/diagnostics" for m in messages), name
