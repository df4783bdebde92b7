"""How a plant run ends when its inputs go wrong, over real DDS, with default-QoS test clients.

Each test drives the plant process with LockstepClient (ROS's default QoS, none of the
project's constants) or a plain rclpy node, as a stranger would.
"""

from __future__ import annotations

import signal
import time

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from lockstep_client import LockstepClient, constant, when_clock_passes
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock

from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario
from ship_graph.messages import make_wrench, stamp_to_ns

ZERO = constant(np.zeros(6))


def plant_params(**overrides):
    return {"dt": 0.05, "duration": 2.0, "input_timeout": 5.0, "startup_timeout": 20.0} | overrides


def run_to_end(client, plant, timeout=30.0) -> int:
    assert client.spin_until(lambda: plant.poll() is not None, timeout), plant.last_lines()
    client.spin_for(0.3)  # the final /diagnostics in flight
    return plant.wait(5.0)


@pytest.fixture
def client_factory(ros_context):
    clients = []

    def make(control, disturbance=ZERO, **kwargs):
        clients.append(LockstepClient(ros_context, control, disturbance, **kwargs))
        return clients[-1]

    yield make
    for c in clients:
        c.close()


def final_status(client):
    status = client.diagnostics[-1].status[0]
    return status, {kv.key: kv.value for kv in status.values}


def test_diverging_controller_ends_the_run_at_the_state_limit(start_node, client_factory):
    def doubling(odom):  # a force that doubles every step: the ship leaves any physical bound
        k = stamp_to_ns(odom.header.stamp) // 50_000_000
        return [make_wrench(np.array([1e6 * 2.0**k, 0, 0, 0, 0, 0]), odom.header.stamp)]

    client = client_factory(doubling)
    plant = start_node("plant", plant_params(duration=60.0))
    start = time.monotonic()
    assert run_to_end(client, plant) == 6
    assert time.monotonic() - start < 15.0
    log = plant.last_lines(30)
    assert (
        "m/s after step" in log
        and "is beyond state_limits.speed = 25 m/s" in log
        and "stopped at t = " in log
    )
    assert np.all(np.isfinite(client.states()))  # nothing non-finite or beyond was published
    assert np.all(np.linalg.norm(client.states()[:, 7:10], axis=1) <= 25.0)
    status, values = final_status(client)
    assert status.level == status.ERROR and values["exit_code"] == "6"


def test_non_finite_state_is_never_published(start_node, client_factory):
    # a finite wrench that makes the state overflow to inf in one step
    client = client_factory(constant([1e8, 0, 0, 1e8, 1e8, 1e8]))
    plant = start_node("plant", plant_params(dt=1.0, substeps=1, max_abs_wrench=1e9, duration=1e4))
    assert run_to_end(client, plant) == 6
    assert np.all(np.isfinite(client.states()))
    assert "state_limits" in plant.last_lines(20) or "not finite" in plant.last_lines(20)


def test_silent_controller_ends_the_run_after_max_missing_steps(start_node, client_factory):
    client = client_factory(ZERO)
    client.answer_until_ns = 500_000_000
    plant = start_node(
        "plant", plant_params(duration=600.0, input_timeout=0.2, max_missing_steps=3, timeout_policy="hold")
    )
    assert client.spin_until(lambda: client.odom and client.stamps_ns()[-1] >= 0.5e9, 30.0)
    start = time.monotonic()
    assert run_to_end(client, plant) == 7
    assert time.monotonic() - start < 3.0  # 3 x 0.2 s, not the wall-clock limit
    expected = (
        "3 consecutive steps without an accepted wrench on /ship/control/wrench, /ship/disturbance/wrench"
    )
    assert expected in plant.last_lines(20)
    assert client.stamps_ns()[-1] == 500_000_000 + 2 * 50_000_000  # stepped on twice under 'hold'


def test_flood_of_bad_wrenches_costs_no_good_input(start_node, client_factory, tmp_path):
    burst = 12_000
    bad = make_wrench(np.array([np.nan, 0, 0, 0, 0, 0]), Clock().clock)

    def flood_at_step_5(odom):
        good = make_wrench(np.array([1e3, 0, 0, 0, 0, 0]), odom.header.stamp)
        if stamp_to_ns(odom.header.stamp) == 5 * 50_000_000:
            bad.header.stamp = odom.header.stamp
            return [bad] * burst + [good]
        return [good]

    client = client_factory(flood_at_step_5, depth=burst + 100)
    # a generous timeout: the point is that no good wrench is lost, even on a loaded machine
    plant = start_node("plant", plant_params(duration=1.0, input_timeout=60.0, max_missing_steps=1))
    assert run_to_end(client, plant, timeout=120.0) == 0, plant.last_lines()
    _, values = final_status(client)
    assert values["control_rejected"] == str(burst) and values["control_rejected_non-finite"] == str(burst)
    assert values["control_accepted"] == "20" and values["control_missing"] == "0"
    log = plant.log_path.read_text()
    assert log.count("rejected wrench") <= 3  # one line per reason per simulated second
    assert len(log) < 20_000


def test_second_wrench_for_a_step_is_a_counted_duplicate(start_node, client_factory):
    def forward_then_backward(odom):
        stamp = odom.header.stamp
        return [make_wrench(np.array([2e4, 0, 0, 0, 0, 0]), stamp), make_wrench(-np.array([2e4] * 6), stamp)]

    client = client_factory(forward_then_backward)
    plant = start_node("plant", plant_params(duration=1.0))
    assert run_to_end(client, plant) == 0
    _, values = final_status(client)
    # the last step's second wrench may come after the plant ended (it waits for no step 20)
    assert values["control_duplicates"] in ("19", "20") and values["control_accepted"] == "20", values
    assert client.states()[-1, 7] > 0.1  # the first (forward) one was applied every step
    assert "the first one is applied" in plant.last_lines(100)


def test_last_diagnostics_are_sent_once_and_carry_the_result(start_node, client_factory):
    client = client_factory(ZERO)
    plant = start_node("plant", plant_params(duration=2.0, diagnostics_period=1.0))
    assert run_to_end(client, plant) == 0
    stamps = [stamp_to_ns(d.header.stamp) for d in client.diagnostics]
    assert stamps == [0, 1_000_000_000, 2_000_000_000]
    status, values = final_status(client)
    assert values["exit_code"] == "0" and values["result"] == "reached its duration"
    assert status.level == status.OK


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_plant_stopped_before_its_duration_exits_5(start_node, client_factory, signum):
    client = client_factory(ZERO)
    plant = start_node("plant", plant_params(duration=600.0))
    assert client.spin_until(lambda: client.odom and client.stamps_ns()[-1] >= 0.5e9, 30.0)
    plant.popen.send_signal(signum)
    assert run_to_end(client, plant) == 5
    name = signal.Signals(signum).name
    assert f"of 600 s: interrupted by {name} before its duration" in plant.last_lines(10)
    _, values = final_status(client)
    assert values["exit_code"] == "5"


class Stranger:
    """A plain rclpy node on the run's domain publishing odometry or /clock (default QoS)."""

    def __init__(self, context, msg_type, topic) -> None:
        self.node = Node("stranger", context=context)
        self.pub = self.node.create_publisher(msg_type, topic, 10)

    def close(self) -> None:
        self.node.destroy_node()


@pytest.mark.parametrize("topic", ["/ship/odom", "/clock"])
def test_second_odometry_or_clock_publisher_stops_the_run(ros_context, start_node, client_factory, topic):
    client = client_factory(ZERO)
    plant = start_node("plant", plant_params(duration=600.0))
    assert client.spin_until(lambda: client.odom and client.stamps_ns()[-1] >= 0.2e9, 30.0)
    stranger = Stranger(ros_context, Odometry if topic == "/ship/odom" else Clock, topic)
    try:
        assert run_to_end(client, plant) == 8
    finally:
        stranger.close()
    assert f"another publisher of {topic} on ROS_DOMAIN_ID" in plant.last_lines(10)
    assert "/stranger" in plant.last_lines(10)


def test_second_plant_on_the_domain_is_refused(start_node, client_factory):
    client = client_factory(ZERO)
    first = start_node("plant", plant_params(duration=600.0))
    assert client.spin_until(lambda: client.odom and client.stamps_ns()[-1] >= 0.2e9, 30.0)
    second = start_node("plant", plant_params(duration=600.0))
    assert client.spin_until(lambda: second.poll() is not None and first.poll() is not None, 30.0)
    assert second.wait(5.0) == 8 and first.wait(5.0) == 8  # both refuse: neither run is trustworthy
    assert "another publisher of /ship/odom" in second.last_lines(10)


def test_controller_refuses_spoofed_odometry_and_stops_answering_after_sigint(ros_context, start_node):
    """The test is the plant here: it publishes odometry, listens to the controller's wrench."""
    node = Node("fake_plant_for_test", namespace="/ship", context=ros_context)
    client = LockstepClient(ros_context, control=None)
    try:
        odom_pub = node.create_publisher(Odometry, "odom", 10)
        heard = client.listen("control/wrench")
        controller = start_node("controller", {})
        assert client.wait_for_talkers(30.0), controller.last_lines()
        assert client.spin_until(lambda: odom_pub.get_subscription_count() >= 2, 30.0)

        def publish(k: int) -> None:
            msg = Odometry()
            msg.header.stamp.nanosec = k * 10_000_000
            msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.orientation.w = 3.095, 9.0, 1.0
            odom_pub.publish(msg)

        for k in range(5):
            publish(k)
            assert client.spin_until(lambda k=k: len(heard) == k + 1, 10.0), controller.last_lines()
        spoofer = Stranger(ros_context, Odometry, "/ship/odom")
        assert client.spin_until(lambda: odom_pub.get_subscription_count() >= 2, 5.0)
        time.sleep(0.5)
        publish(5)  # two publishers now: the controller answers neither
        client.spin_for(1.0)
        assert len(heard) == 5
        assert "odometry refused: 2 publishers on /ship/odom" in controller.last_lines(20)
        spoofer.close()
        for k in range(6, 40):  # answered again once the spoofer is gone
            publish(k)
            if client.spin_until(lambda: len(heard) > 5, 0.5):
                break
        assert len(heard) > 5
        controller.popen.send_signal(signal.SIGINT)
        time.sleep(0.3)
        answered = len(heard)
        for k in range(40, 45):
            publish(k)
        client.spin_for(0.5)
        assert len(heard) == answered  # nothing answered after the signal
        assert controller.wait(5.0) == 0
    finally:
        client.close()
        node.destroy_node()


def test_spoofed_odometry_during_a_run_is_never_answered(tmp_path):
    """A stranger publishes odometry (stamp 99 s, x = 1000 m) as soon as its writer exists."""
    threads = []

    def spoof(watcher, _executor) -> None:
        node = Node("stranger", namespace="/ship", context=watcher.context)
        pub = node.create_publisher(Odometry, "odom", 10)
        msg = Odometry()
        msg.header.stamp.sec = 99
        msg.header.frame_id, msg.child_frame_id = "world_ned", "base_link_frd"
        msg.pose.pose.position.x, msg.pose.pose.orientation.w = 1000.0, 1.0
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            pub.publish(msg)
            time.sleep(0.005)
        node.destroy_node()

    def on_started(_processes, domain_id):
        threads.append(when_clock_passes(domain_id, 1, spoof))

    result = run(
        load_scenario("paper_uncertain_compensated"), tmp_path / "run", duration=60.0, on_started=on_started
    )
    assert not result.ok and "another publisher of /ship/odom" in result.failures["plant"]
    with AnyReader([tmp_path / "run" / "bag"]) as reader:
        stamps = {
            (c.topic, t)
            for c, t, _ in reader.messages()
            if c.topic in ("/ship/control/wrench", "/ship/disturbance/wrench", "/ship/odom")
        }
    assert not any(t >= 99 * 10**9 for _, t in stamps)  # nothing answered or recorded the spoof


def test_a_second_wrench_publisher_stops_the_run(ros_context, start_node, client_factory):
    client = client_factory(ZERO)
    plant = start_node("plant", plant_params(duration=600.0))
    assert client.spin_until(lambda: client.odom and client.stamps_ns()[-1] >= 0.2e9, 30.0)
    intruder = Node("intruder", namespace="/ship", context=ros_context)
    intruder.create_publisher(WrenchStamped, "control/wrench", 10)
    try:
        assert run_to_end(client, plant) == 8
    finally:
        intruder.destroy_node()
    log = plant.last_lines(10)
    assert "2 publishers of /ship/control/wrench" in log and "/ship/intruder" in log


def test_the_runner_names_the_second_input_publisher_the_plant_stopped_for(tmp_path):
    """Exit 8 for a second control/wrench publisher: the runner's line names that topic, as
    the plant's own line does, not 'odometry or /clock'."""

    def intrude(watcher, _executor) -> None:
        node = Node("intruder", namespace="/ship", context=watcher.context)
        node.create_publisher(WrenchStamped, "control/wrench", 10)
        time.sleep(3.0)  # matched until the plant has stopped for it
        node.destroy_node()

    def on_started(_processes, domain_id):
        when_clock_passes(domain_id, 0.5, intrude)

    result = run(
        load_scenario("paper_uncertain_compensated"), tmp_path / "run", duration=60.0, on_started=on_started
    )
    assert result.exit_codes["plant"] == 8, result.failures
    why = result.failures["plant"]
    reason = why.split("; the plant logged: ")[0]
    assert "another publisher of /ship/control/wrench" in reason and "odometry or /clock" not in reason, why
    assert "2 publishers of /ship/control/wrench" in why and "/ship/intruder" in why, why


def test_a_flood_from_a_second_publisher_under_warn_does_not_stall_the_steps(
    ros_context, start_node, client_factory
):
    """extra_input_publishers: warn; a second control/wrench publisher sends 12,000 NaN wrenches
    within step 5: the run takes about as long as the same run without the flood (before: 5.7-10 s
    more, the plant taking about 600 us for each wrench it refused)."""
    import os

    burst = int(os.environ.get("BURST", "12000"))
    flooder = Node("flooder", namespace="/ship", context=ros_context)
    flood_pub = flooder.create_publisher(WrenchStamped, "control/wrench", burst + 100)
    bad = make_wrench(np.array([np.nan, 0, 0, 0, 0, 0]), Clock().clock)

    def answer(flood: bool):
        def control(odom):
            if flood and stamp_to_ns(odom.header.stamp) == 5 * 50_000_000:
                bad.header.stamp = odom.header.stamp
                publishing = time.monotonic()
                for _ in range(burst):
                    flood_pub.publish(bad)
                published.append(time.monotonic() - publishing)
            return [make_wrench(np.array([1e3, 0, 0, 0, 0, 0]), odom.header.stamp)]

        return control

    walls, published = {}, []
    try:
        for flood in (False, True):
            client = client_factory(answer(flood))
            plant = start_node(
                "plant",
                plant_params(
                    duration=1.0, input_timeout=60.0, extra_input_publishers="warn", startup_timeout=30.0
                ),
            )
            assert client.spin_until(lambda c=client: c.odom, 60.0), plant.last_lines()
            started = time.monotonic()  # from step 0: the start-up of a process is not the point
            assert run_to_end(client, plant, timeout=120.0) == 0, plant.last_lines()
            walls[flood] = time.monotonic() - started
            _, values = final_status(client)
            assert values["control_accepted"] == "20" and values["control_missing"] == "0"
            if flood:  # refused, or (once the step had its good wrench) counted as duplicates;
                # under load DDS may still be delivering the last of the burst when the 1 s run
                # ends (8,912 of 12,000 counted once, at load 6): most, never more
                refused = int(values.get("control_rejected_non-finite", 0))
                assert burst // 2 <= refused + int(values["control_duplicates"]) <= burst, values
            client.close()
    finally:
        flooder.destroy_node()
    print(
        f"1 s run, from step 0: {walls[False]:.2f} s clean, {walls[True]:.2f} s with {burst} wrenches "
        f"({published[0]:.2f} s of it the client publishing them before it answers step 5)"
    )
    # the plant's share: the client's own publishing (0.7-1.7 s here) holds its answer back
    assert walls[True] - published[0] <= 2.0 * walls[False] + 2.0, (walls, published)
