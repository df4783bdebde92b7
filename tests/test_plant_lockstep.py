"""The plant node as a real process, answered over DDS by a client in the test."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from lockstep_client import LockstepClient, constant

from ship_graph.messages import make_wrench
from ship_plant.vessel import load_vessel

DT = 0.05
ANSWER_ZERO = constant(np.zeros(6))


def plant_params(**overrides):
    return {"dt": DT, "duration": 1.0, "input_timeout": 5.0, "startup_timeout": 20.0} | overrides


@pytest.fixture
def client_factory(ros_context):
    clients = []

    def make(control, disturbance=ANSWER_ZERO):
        clients.append(LockstepClient(ros_context, control, disturbance))
        return clients[-1]

    yield make
    for c in clients:
        c.close()


def run_to_end(client, plant, timeout=30.0, odometry=None):
    """Answer until the plant exits; then handle its last messages (odometry: how many it sent,
    when known: a fixed spin misses some under load)."""
    assert client.spin_until(lambda: plant.poll() is not None, timeout), plant.last_lines()
    if odometry is None:
        client.spin_for(0.2)
    else:
        client.spin_until_odometry(odometry)
    return plant.wait(5.0)


def test_odometry_frames_and_strictly_increasing_stamps(start_node, client_factory):
    client = client_factory(constant(np.zeros(6)))
    plant = start_node("plant", plant_params(duration=2.0))
    assert run_to_end(client, plant, odometry=round(2.0 / DT) + 1) == 0
    assert len(client.odom) == round(2.0 / DT) + 1
    assert {m.header.frame_id for m in client.odom} == {"world_ned"}
    assert {m.child_frame_id for m in client.odom} == {"base_link_frd"}
    stamps = client.stamps_ns()
    assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False))
    assert stamps[0] == 0 and stamps[-1] == round(2.0e9)


def test_clock_advances_only_while_the_client_answers(start_node, client_factory):
    client = client_factory(constant(np.zeros(6)))
    start_node("plant", plant_params(duration=10.0, input_timeout=30.0))
    assert client.spin_until(lambda: client.odom and client.stamps_ns()[-1] >= 0.5e9, 20.0)
    client.answering = False
    client.spin_for(0.5)
    frozen = list(client.clock_ns)
    client.spin_for(1.5)
    assert client.clock_ns[-1] == frozen[-1]  # nothing new while unanswered
    assert 0.5e9 <= client.clock_ns[-1] <= 0.5e9 + 2 * DT * 1e9
    client.answering = True  # the plant is still waiting, not stuck: answer the awaited step
    odom = client.odom[-1]
    client._on_odom(odom)
    client.spin_for(0.5)
    assert client.clock_ns[-1] > frozen[-1]


def test_constant_surge_force_reaches_the_terminal_speed(start_node, client_factory):
    force = 2.0e4
    vessel = load_vessel()
    d1, q1 = vessel.linear_damping[0], vessel.quadratic_damping[0]
    u_terminal = (-d1 + math.sqrt(d1 * d1 + 4 * q1 * force)) / (2 * q1)
    client = client_factory(constant([force, 0, 0, 0, 0, 0]))
    plant = start_node("plant", plant_params(dt=0.5, substeps=50, duration=150.0, initial_pose=[0.0] * 6))
    assert run_to_end(client, plant, timeout=60.0, odometry=301) == 0
    assert client.states()[-1, 7] == pytest.approx(u_terminal, rel=1e-6)


def test_nan_wrench_is_rejected_and_counted_and_the_plant_goes_on(start_node, client_factory, tmp_path):
    def answer(odom):
        good = make_wrench(np.array([1e3, 0, 0, 0, 0, 0]), odom.header.stamp)
        if odom.header.stamp.sec == 0 and odom.header.stamp.nanosec == 250_000_000:
            bad = make_wrench(np.array([math.nan, 0, 0, 0, 0, 0]), odom.header.stamp)
            return [bad, good]
        return [good]

    client = client_factory(answer)
    plant = start_node("plant", plant_params(duration=1.0))
    assert run_to_end(client, plant, odometry=21) == 0
    assert len(client.odom) == 21
    final = client.last_diagnostics()
    assert final["control_rejected"] == "1"
    assert final["control_accepted"] == "20"
    assert final["control_missing"] == "0"
    assert "rejected wrench on /ship/control/wrench: non-finite component" in plant.last_lines(100)


@pytest.mark.parametrize("policy", ["hold", "zero", "stop"])
def test_client_that_stops_answering_meets_the_timeout_policy(start_node, client_factory, policy):
    client = client_factory(constant([1e4, 0, 0, 0, 0, 0]))
    client.answer_until_ns = 500_000_000
    params = plant_params(duration=1.0, input_timeout=0.1, timeout_policy=policy, max_missing_steps=0)
    plant = start_node("plant", params)
    assert client.spin_until(lambda: client.odom and client.stamps_ns()[-1] >= 0.5e9, 20.0)
    start = time.monotonic()
    code = run_to_end(client, plant, timeout=20.0, odometry=None if policy == "stop" else 21)
    assert time.monotonic() - start < 10.0
    log = plant.last_lines(200)
    assert "no wrench on /ship/control/wrench within 0.1 s, policy" in log
    if policy == "stop":
        assert code == 4 and "stopped at t = 0.5" in log
        return
    assert code == 0
    assert client.stamps_ns()[-1] == 1_000_000_000
    missing = int(client.last_diagnostics()["control_missing"])
    assert missing == 10  # steps at t = 0.5, 0.55, ..., 0.95 s
    u = client.states()[:, 7]
    if policy == "hold":
        assert u[-1] > u[11]  # the held thrust keeps accelerating the ship
    else:
        assert u[-1] < u[11]  # zero thrust: the ship slows down


def test_two_runs_with_the_same_inputs_are_bit_identical(start_node, client_factory):
    def answer(odom):
        t = odom.header.stamp.sec + 1e-9 * odom.header.stamp.nanosec
        tau = np.array([2e4 * math.cos(t), 5e3 * math.sin(2 * t), 0, 1e3, 0, 2e3 * math.cos(t)])
        return [make_wrench(tau, odom.header.stamp)]

    runs = []
    for _ in range(2):
        client = client_factory(answer)
        plant = start_node(
            "plant", plant_params(duration=2.0, initial_velocity=[1.0, 0.1, 0.0, 0.02, 0.0, 0.01])
        )
        assert run_to_end(client, plant, odometry=41) == 0
        runs.append((client.stamps_ns(), client.states()))
        client.close()
    assert runs[0][0] == runs[1][0]
    assert np.array_equal(runs[0][1], runs[1][1])
    assert len(runs[0][0]) == 41


def test_real_time_mode_steps_on_the_wall_clock_and_zeroes_stale_wrenches(start_node, client_factory):
    answered = []

    def thrust_for_a_while(odom):  # answers 25 odometry messages, then falls silent
        answered.append(odom.header.stamp)
        return [make_wrench(np.array([1e4, 0, 0, 0, 0, 0]), odom.header.stamp)] if len(answered) <= 25 else []

    client = client_factory(thrust_for_a_while)
    start = time.monotonic()
    plant = start_node(
        "plant", plant_params(dt=0.02, duration=3.0, time_mode="realtime", staleness_limit=0.3)
    )
    assert run_to_end(client, plant, timeout=30.0, odometry=151) == 0
    elapsed = time.monotonic() - start
    assert 3.0 <= elapsed < 20.0  # real time: no faster than the wall clock
    assert client.stamps_ns()[-1] == 3_000_000_000  # /clock went on without answers
    diagnostics = client.last_diagnostics()
    assert int(diagnostics["control_accepted"]) == 25 and int(diagnostics["control_stale"]) == 1
    assert "older than staleness_limit = 0.3 s: using zero" in plant.last_lines(100)


def test_two_ships_share_one_graph_by_namespace(ros_context, start_node):
    clients = {
        ns: LockstepClient(ros_context, constant([force, 0, 0, 0, 0, 0]), ANSWER_ZERO, namespace=ns)
        for ns, force in (("/ship", 1e4), ("/ship2", -1e4))
    }
    try:
        # one clock per graph: the second ship's plant leaves /clock to the first
        plants = {
            ns: start_node("plant", plant_params(duration=1.0, publish_clock=ns == "/ship"), namespace=ns)
            for ns in clients
        }
        deadline = time.monotonic() + 30.0
        while any(p.poll() is None for p in plants.values()) and time.monotonic() < deadline:
            for client in clients.values():  # both answer, side by side
                client.spin_for(0.005)
        for client in clients.values():
            client.spin_until_odometry(21)
        assert all(p.wait(5.0) == 0 for p in plants.values())
        for ns, client in clients.items():
            assert len(client.odom) == 21, ns
        assert clients["/ship"].states()[-1, 7] > 0 > clients["/ship2"].states()[-1, 7]  # each its own thrust
    finally:
        for client in clients.values():
            client.close()
