"""The sensor and estimator nodes over real DDS: the bag is what the configuration says, twice the same.

A scenario run (the runner, every node a process) with GNSS, IMU and compass at their own
rates and latencies: in the bag each stream's stamps are its measurement instants, and the
step it was delivered at (sensors/delivered's counts) is its stamp plus its latency, exactly;
two runs give the same bag.  A sensor node fed a non-finite state refuses it in one line and
goes on.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import yaml
from nav_msgs.msg import Odometry
from rosbags.highlevel import AnyReader
from std_msgs.msg import UInt64MultiArray

from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario, packaged_scenarios
from ship_graph.messages import fill_odometry, ns_to_stamp
from ship_graph.topics import WORLD_FRAME_ID, WRITER_QOS

DT = 0.01
SENSORS = {
    "seed": 3,
    "gnss": {"preset": "sbas", "rate": 5.0, "latency": 10},
    "imu": {"rate": 50.0, "latency": 1},
    "compass": {"rate": 10.0, "latency": 3},
}
ESTIMATOR = {
    "gnss": {"preset": "sbas"},
    "imu": {"rate": 50.0},
    "initial_pose": [3.0, 9.0, 0.0, 0.0, 0.0, 1.4056476493802699],
    "initial_velocity": [1.0, 0.0, 0.0, 0.0, 0.0, 0.00888643174623553],
}
LATENCY = {"fix": 10, "vel": 10, "imu": 1, "heading": 3}
PERIOD = {"fix": 20, "vel": 20, "imu": 2, "heading": 10}
TOPIC = {
    "fix": "/ship/sensors/gnss/fix",
    "vel": "/ship/sensors/gnss/vel",
    "imu": "/ship/sensors/imu/data",
    "heading": "/ship/sensors/heading",
}


def scenario_file(tmp_path):
    data = yaml.safe_load(packaged_scenarios()["paper_path_sailing_compensated"].read_text())
    data["/**/sensors"] = {"ros__parameters": SENSORS}
    data["/**/estimator"] = {"ros__parameters": ESTIMATOR}
    path = tmp_path / "sensing.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def read_bag(bag):
    """(topic -> decoded messages, topic -> [(bag time, the message serialized again)]).

    Serialized again: a NavSatFix's CDR has padding after its status that the writer need not
    zero (seen differing between two runs of the same content)."""
    out: dict[str, list] = {}
    raw_out: dict[str, list] = {}
    with AnyReader([bag]) as reader:
        for connection, t, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            out.setdefault(connection.topic, []).append(msg)
            again = bytes(reader.typestore.serialize_cdr(msg, connection.msgtype))
            raw_out.setdefault(connection.topic, []).append((t, again))
    return out, raw_out


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sensing")
    path = scenario_file(tmp)
    bags = []
    for name in ("a", "b"):
        result = run(load_scenario(str(path)), tmp / name, duration=3.0)
        assert result.ok, result.failures
        bags.append(read_bag(tmp / name / "bag"))
    return bags


def test_rates_and_latencies_are_exact_in_the_bag(two_runs):
    (messages, _), _ = two_runs
    delivered = [list(m.data) for m in messages["/ship/sensors/delivered"]]
    assert [d[0] for d in delivered] == [round(k * DT * 1e9) for k in range(301)]  # one per step
    for i, stream in enumerate(("fix", "vel", "imu", "heading")):
        stamps = [stamp_ns(m) for m in messages[TOPIC[stream]]]
        # measured every PERIOD steps from t = 0, delivered LATENCY steps later, all of them up to 3 s
        expected = [round(k * DT * 1e9) for k in range(0, 301 - LATENCY[stream], PERIOD[stream])]
        assert stamps == expected, stream
        # the step at which the n-th message was delivered: where the count first reached n
        at = {}
        for d in delivered:
            for n in range(len(at) + 1, d[1 + i] + 1):
                at[n] = d[0]
        assert [at[n + 1] - s for n, s in enumerate(stamps)] == [round(LATENCY[stream] * DT * 1e9)] * len(
            stamps
        )


def test_messages_carry_their_frames_and_covariances(two_runs):
    (messages, _), _ = two_runs
    fix = messages[TOPIC["fix"]][0]
    assert fix.header.frame_id == "gnss_link" and fix.status.status == 1  # SBAS fix
    assert fix.position_covariance_type == 2  # diagonal known
    sigma_h = 1.0 / math.sqrt(2 * math.log(2))
    assert math.isclose(fix.position_covariance[0], sigma_h**2, rel_tol=1e-9)
    imu = messages[TOPIC["imu"]][0]
    assert imu.header.frame_id == "imu_link"
    assert 9.5 < imu.linear_acceleration.z < 10.1  # FLU: +g up (REP-145)
    assert math.isclose(imu.angular_velocity_covariance[0], 0.009**2 + 0.0005**2)
    filtered = messages["/ship/odometry/filtered"]
    assert len(filtered) == 301
    assert (filtered[0].header.frame_id, filtered[0].child_frame_id) == ("odom", "base_link")
    (static,) = messages["/tf_static"]
    children = {t.child_frame_id: t.header.frame_id for t in static.transforms}
    assert {children[f] for f in ("imu_link", "gnss_link", "compass_link")} == {"base_link_frd"}
    assert children["odom"] == "world"


def test_estimate_against_truth_in_the_bag(two_runs):
    (messages, _), _ = two_runs
    truth = {stamp_ns(m): m.pose.pose.position for m in messages["/ship/odom"]}
    errors = []
    for m in messages["/ship/odometry/filtered"]:
        p, t = m.pose.pose.position, truth[stamp_ns(m)]
        errors.append([p.y - t.x, p.x - t.y])  # ENU -> NED
    rms = float(np.sqrt(np.mean(np.square(errors))))
    assert rms <= 1.0 / math.sqrt(2 * math.log(2)), rms  # within the SBAS receiver's sigma


def test_two_runs_give_the_same_bag(two_runs):
    (_, a), (_, b) = two_runs
    topics = [*TOPIC.values(), "/ship/sensors/delivered", "/ship/odometry/filtered", "/ship/odom"]
    for topic in topics:
        # whole: a sensor node that lags the plant measures every step before it exits (it lost
        # the last GNSS fixes so under load: test_a_sensor_node_stopped_while_behind_...)
        assert [raw for _, raw in a[topic]] == [raw for _, raw in b[topic]], topic
        assert [t for t, _ in a[topic]] == [t for t, _ in b[topic]], topic  # delivered: its t_ns
    assert len(a["/ship/sensors/imu/data"]) > 100


def test_a_non_finite_state_is_refused_in_one_line_and_the_node_goes_on(ros_context, start_node):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from ship_graph.topics import ALL_READER_QOS

    node = rclpy.create_node("fake_plant", namespace="/ship", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    odom_pub = node.create_publisher(Odometry, "odom", WRITER_QOS)
    heard: list[list[int]] = []
    node.create_subscription(
        UInt64MultiArray, "sensors/delivered", lambda m: heard.append(list(m.data)), ALL_READER_QOS
    )
    sensors = start_node("sensors", {"dt": DT, "gnss": {"rate": 100.0}, "imu": {"rate": 100.0}})

    def spin_until(done, timeout):
        end = time.monotonic() + timeout
        while not done() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        return done()

    try:
        assert spin_until(lambda: odom_pub.get_subscription_count() == 1, 30.0), sensors.last_lines()
        spin_until(lambda: False, 0.5)
        x = np.array([3.0, 9.0, 0.0, 1.0, 0, 0, 0, 1.0, 0, 0, 0, 0, 0])
        for k in range(6):
            msg = Odometry()
            msg.header.frame_id = WORLD_FRAME_ID
            msg.header.stamp = ns_to_stamp(round(k * DT * 1e9))
            state = x.copy()
            if k == 2:
                state[0] = math.nan
            if k == 3:
                state[8] = math.inf
            odom_pub.publish(fill_odometry(msg, state))
        assert spin_until(lambda: len(heard) == 6, 20.0), (heard, sensors.last_lines())
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
    assert sensors.poll() is None  # still running
    assert [h[-1] for h in heard] == [0, 0, 1, 2, 2, 2]  # refused: steps 2 and 3
    assert [h[1] for h in heard] == [1, 2, 2, 2, 3, 4]  # fixes: none from the refused states
    lines = [line for line in sensors.last_lines(200).splitlines() if "not finite" in line]
    assert len(lines) == 2 and "t = 0.020 s" in lines[0] and "t = 0.030 s" in lines[1], lines


def test_a_sensor_node_stopped_while_behind_the_plant_still_measures_every_step(ros_context, start_node):
    """The runner stops the sensors once the plant exited; a sensor node that lags (an observer,
    not in the lockstep: under load it did, and the run's last GNSS fixes were lost) answers the
    odometry still in its reader before it exits, so the record has every step."""
    import signal

    import rclpy
    from rclpy.duration import Duration
    from rclpy.executors import SingleThreadedExecutor

    from ship_graph.topics import ALL_READER_QOS

    node = rclpy.create_node("fake_plant", namespace="/ship", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    odom_pub = node.create_publisher(Odometry, "odom", WRITER_QOS)
    heard: list[int] = []
    node.create_subscription(
        UInt64MultiArray, "sensors/delivered", lambda m: heard.append(int(m.data[0])), ALL_READER_QOS
    )
    sensors = start_node("sensors", {"dt": DT})

    def spin_until(done, timeout):
        end = time.monotonic() + timeout
        while not done() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        return done()

    steps = 300
    try:
        assert spin_until(lambda: odom_pub.get_subscription_count() == 1, 30.0), sensors.last_lines()
        spin_until(lambda: False, 0.5)
        x = np.array([3.0, 9.0, 0.0, 1.0, 0, 0, 0, 1.0, 0, 0, 0, 0, 0])
        for k in range(steps):  # the plant's last 3 s in a burst, faster than the node measures
            msg = Odometry()
            msg.header.frame_id = WORLD_FRAME_ID
            msg.header.stamp = ns_to_stamp(round(k * DT * 1e9))
            odom_pub.publish(fill_odometry(msg, x))
        assert odom_pub.wait_for_all_acked(Duration(seconds=10.0))  # as the plant, before it exits
        sensors.popen.send_signal(signal.SIGINT)  # as the runner, once the plant exited
        assert spin_until(lambda: sensors.poll() is not None, 30.0), sensors.last_lines()
        spin_until(lambda: len(heard) >= steps, 10.0)
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
    assert sensors.poll() == 0, sensors.last_lines()
    assert heard == [round(k * DT * 1e9) for k in range(steps)], (len(heard), sensors.last_lines())
