"""The recorder over DDS: bad messages, other publishers of odometry, QoS a player can use."""

from __future__ import annotations

import re
import time

import rclpy
import yaml
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray

from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario
from ship_graph.lifecycle import spin_until
from ship_graph.messages import make_wrench, ns_to_stamp
from ship_graph.topics import ACCEPTED_WRENCHES_TOPIC, ALL_READER_QOS, WRITER_QOS
from ship_recorder.run_topics import PUBLISHED_BY, resolve

NS = 1_000_000_000
DT = NS // 100


class StandIn:
    """Test nodes on the recorder's domain: a stand-in plant (odom, /clock, /diagnostics, its QoS)."""

    def __init__(self, context):
        self.context = context
        self.executor = SingleThreadedExecutor(context=context)
        self.nodes = []
        self.plant = self.node("plant")
        self.odom = self.plant.create_publisher(Odometry, "odom", WRITER_QOS)
        self.clock = self.plant.create_publisher(Clock, "/clock", WRITER_QOS)
        self.diagnostics = self.plant.create_publisher(DiagnosticArray, "/diagnostics", WRITER_QOS)
        self.accepted = self.plant.create_publisher(Float64MultiArray, ACCEPTED_WRENCHES_TOPIC, WRITER_QOS)

    def node(self, name):
        node = rclpy.create_node(name, namespace="/ship", context=self.context)
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def spin_until(self, done, timeout):
        return spin_until(self.executor, done, timeout)

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        spin_until(self.executor, lambda: time.monotonic() >= end, seconds + 1.0)

    def step(self, k, publisher=None):
        odom = Odometry()
        odom.header.stamp = ns_to_stamp(k * DT)
        odom.header.frame_id = "world_ned"
        odom.pose.pose.position.x = float(k)
        (publisher or self.odom).publish(odom)
        if publisher is None:
            self.clock.publish(Clock(clock=ns_to_stamp(k * DT)))

    def close(self):
        self.executor.shutdown(timeout_sec=1.0)
        for node in self.nodes:
            node.destroy_node()


def read_bag(bag):
    """topic -> [(bag time, decoded message)] (rosbags decodes every one of them)."""
    out: dict[str, list] = {}
    with AnyReader([bag]) as reader:
        for connection, t, raw in reader.messages():
            out.setdefault(connection.topic, []).append((t, reader.deserialize(raw, connection.msgtype)))
    return out


def test_bad_messages_among_good_ones_never_stop_the_recorder(ros_context, start_node, tmp_path):
    stand_in = StandIn(ros_context)
    controller = stand_in.node("controller")
    # a publisher with default QoS (reliable, volatile, keep-last 10): as any ROS 2 tool
    wrench = controller.create_publisher(WrenchStamped, "control/wrench", 10)
    bag = tmp_path / "bag"
    recorder = start_node(
        "recorder", {"output_dir": str(bag), "clients": ["controller"], "startup_timeout": 3.0}
    )
    try:
        assert stand_in.spin_until(lambda: stand_in.odom.get_subscription_count() > 0, 30.0), (
            recorder.last_lines()
        )
        assert wrench.get_subscription_count() == 1
        good = [make_wrench([float(k), 0, 0, 0, 0, 0], ns_to_stamp(k * DT)) for k in range(300)]
        raw_good = serialize_message(good[0])
        bad_stamps = []
        for sec, nanosec in ((-1, 0), (2**31 - 1, 0), (5, 1_500_000_000), (-(2**31), 999_999_999)):
            msg = make_wrench([-1.0, 0, 0, 0, 0, 0], Time(sec=0))
            msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
            bad_stamps.append(msg)
        malformed = [
            raw_good[:3],
            raw_good[:11],
            raw_good[:-8],
            raw_good + b"\x00" * 9,
            b"\x00\x07\x00\x00" + raw_good[4:],
        ]
        sent_bad_stamps = 0
        for k, msg in enumerate(good):
            stand_in.step(k)
            wrench.publish(msg)
            if k % 10 == 5:  # among the good ones: a bad stamp, a message that does not decode, a bad /clock
                wrench.publish(bad_stamps[(k // 10) % len(bad_stamps)])
                sent_bad_stamps += 1
                wrench.publish(malformed[(k // 10) % len(malformed)])
                bad_clock = Clock()
                bad_clock.clock.sec = -5
                stand_in.clock.publish(bad_clock)
            if k % 50 == 0:
                stand_in.spin_for(0.05)
        stand_in.spin_for(1.5)
        assert recorder.poll() is None, recorder.last_lines(30)
        assert recorder.stop() == 0
    finally:
        stand_in.close()
    log = recorder.log_path.read_text()
    assert "Traceback" not in log
    recorded = read_bag(bag)
    wrenches = recorded["/ship/control/wrench"]
    assert len(wrenches) == 300 + sent_bad_stamps  # every good one, every decodable one; no malformed
    good_ones = [(t, m.wrench.force.x) for t, m in wrenches if m.wrench.force.x >= 0]
    assert good_ones == [(k * DT, float(k)) for k in range(300)]
    # a bad stamp takes the latest good stamp: one of the steps already seen, never its own
    good_times = {k * DT for k in range(300)}
    assert all(t in good_times for t, m in wrenches if m.wrench.force.x < 0)
    clocks = recorded["/clock"]
    assert len(clocks) == 300 + 30 and sum(1 for _, m in clocks if m.clock.sec < 0) == 30
    assert all(t in good_times for t, _ in clocks)
    # counted, and logged at most once per topic and reason per wall second
    assert re.search(r"/ship/control/wrench 30 malformed", log), log[-2000:]
    assert re.search(r"/ship/control/wrench 30 bad stamp", log) and re.search(r"/clock 30 bad stamp", log)
    malformed_lines = [line for line in log.splitlines() if "does not decode" in line]
    assert 1 <= len(malformed_lines) <= 10, malformed_lines


def test_odometry_from_another_node_is_refused_and_named(ros_context, start_node, tmp_path):
    stand_in = StandIn(ros_context)
    bag = tmp_path / "bag"
    recorder = start_node("recorder", {"output_dir": str(bag), "clients": [], "startup_timeout": 3.0})
    try:
        assert stand_in.spin_until(lambda: stand_in.odom.get_subscription_count() > 0, 30.0), (
            recorder.last_lines()
        )
        for k in range(50):
            stand_in.step(k)
        stand_in.spin_for(1.0)
        intruder_node = stand_in.node("intruder")
        intruder = intruder_node.create_publisher(Odometry, "odom", WRITER_QOS)
        assert stand_in.spin_until(lambda: intruder.get_subscription_count() > 0, 10.0)
        stand_in.spin_for(1.0)  # the recorder sees two publishers matched
        for k in range(50, 100):
            stand_in.step(k)
            stand_in.step(10_000 + k, publisher=intruder)
        stand_in.spin_for(1.0)
        intruder_node.destroy_publisher(intruder)
        stand_in.spin_for(1.5)  # the plant is the sole publisher again
        for k in range(100, 150):
            stand_in.step(k)
        stand_in.spin_for(1.0)
        # a volatile publisher (default QoS) never matches the transient-local subscription: warned
        volatile = intruder_node.create_publisher(Odometry, "odom", 10)
        for k in range(20_000, 20_010):
            stand_in.step(k, publisher=volatile)
        stand_in.spin_for(3.5)
        assert recorder.stop() == 0
    finally:
        stand_in.close()
    recorded = read_bag(bag)
    odom = [t for t, _ in recorded["/ship/odom"]]
    assert odom == [k * DT for k in [*range(50), *range(100, 150)]]
    assert len(recorded["/clock"]) == 150  # /clock had one publisher all along
    log = recorder.log_path.read_text()
    assert "only the plant may publish here; publishers: " in log
    named = [line for line in log.splitlines() if "only the plant may publish here" in line]
    assert all("/ship/intruder" in line and "/ship/plant" in line for line in named), named
    assert re.search(r"/ship/odom 1\d\d refused", log)  # 50 of the plant's and 50 of the intruder's
    unmatched = [line for line in log.splitlines() if "not matched: their QoS is incompatible" in line]
    assert len(unmatched) == 1 and "/ship/intruder (reliable, volatile)" in unmatched[0], unmatched
    assert "(reliable, transient_local, fixed when" in unmatched[0]


def qos_from_recorded(profile: dict) -> QoSProfile:
    """A recorded offered QoS (rosbag2 version 9) as an rclpy QoSProfile, as a player needs it.

    History and depth are not reported by DDS (recorded as unknown / 0): keep-last 10, as
    rosbag2 play does then.
    """

    def duration(d):
        return Duration(seconds=d["sec"], nanoseconds=d["nsec"])

    history = profile["history"]
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if history == "keep_all" else HistoryPolicy.KEEP_LAST,
        depth=profile["depth"] if history == "keep_last" and profile["depth"] > 0 else 10,
        reliability=ReliabilityPolicy[profile["reliability"].upper()],
        durability=DurabilityPolicy[profile["durability"].upper()],
        deadline=duration(profile["deadline"]),
        lifespan=duration(profile["lifespan"]),
        liveliness=LivelinessPolicy[profile["liveliness"].upper()],
        liveliness_lease_duration=duration(profile["liveliness_lease_duration"]),
        avoid_ros_namespace_conventions=profile["avoid_ros_namespace_conventions"],
    )


def test_a_player_with_the_recorded_qos_drives_a_controller(ros_context, start_node, tmp_path):
    result = run(load_scenario("paper_uncertain_compensated"), tmp_path / "run", duration=1.0)
    assert result.ok, result.failures
    bag = tmp_path / "run" / "bag"
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    offered = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
        for t in info["topics_with_message_count"]
    }
    assert set(offered) >= {"/ship/odom", "/clock", "/ship/control/wrench", "/ship/disturbance/wrench"}
    one_publisher = [  # the plant, a client (this scenario has no sensors)
        resolve(t)
        for node in ("plant", "controller", "disturbance")
        for t in PUBLISHED_BY[node]
        if t != "/diagnostics"
    ]
    assert all(len(offered[t]) == 1 for t in one_publisher), offered
    assert len(offered["/diagnostics"]) >= 1
    (odom_offer,) = offered["/ship/odom"]
    assert odom_offer["reliability"] == "reliable" and odom_offer["durability"] == "transient_local"
    assert set(odom_offer) == {
        "history",
        "depth",
        "reliability",
        "durability",
        "deadline",
        "lifespan",
        "liveliness",
        "liveliness_lease_duration",
        "avoid_ros_namespace_conventions",
    }
    recorded = read_bag(bag)
    odom_raw = [m for _, m in recorded["/ship/odom"]]
    assert len(odom_raw) == 101, ({t: len(v) for t, v in recorded.items()}, result.failures)
    answered = {t: m.wrench.force.x for t, m in recorded["/ship/control/wrench"]}

    # the player: a node publishing the recorded odometry with exactly the recorded QoS
    qos = qos_from_recorded(odom_offer)
    player = rclpy.create_node("plant", namespace="/ship", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(player)
    publisher = player.create_publisher(Odometry, "odom", qos)
    heard: dict[int, float] = {}
    player.create_subscription(
        WrenchStamped,
        "control/wrench",
        lambda m: heard.__setitem__(m.header.stamp.sec * NS + m.header.stamp.nanosec, m.wrench.force.x),
        ALL_READER_QOS,
    )
    try:
        controller = start_node("controller", {})
        assert spin_until(executor, lambda: publisher.get_subscription_count() > 0, 30.0), (
            controller.last_lines()
        )
        (endpoint,) = player.get_publishers_info_by_topic("/ship/odom")
        assert endpoint.qos_profile.reliability == qos.reliability
        assert endpoint.qos_profile.durability == qos.durability
        for k, rec in enumerate(odom_raw[:50]):  # lockstep: each odometry, then its answer
            msg = Odometry()
            msg.header.stamp = Time(sec=int(rec.header.stamp.sec), nanosec=int(rec.header.stamp.nanosec))
            msg.header.frame_id, msg.child_frame_id = rec.header.frame_id, rec.child_frame_id
            p, q = rec.pose.pose.position, rec.pose.pose.orientation
            v, w = rec.twist.twist.linear, rec.twist.twist.angular
            msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = p.x, p.y, p.z
            o = msg.pose.pose.orientation
            o.x, o.y, o.z, o.w = q.x, q.y, q.z, q.w
            msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.linear.z = v.x, v.y, v.z
            msg.twist.twist.angular.x, msg.twist.twist.angular.y, msg.twist.twist.angular.z = w.x, w.y, w.z
            publisher.publish(msg)
            assert spin_until(executor, lambda k=k: len(heard) > k, 10.0), (k, controller.last_lines())
    finally:
        executor.shutdown(timeout_sec=1.0)
        player.destroy_node()
    # the controller answered every replayed step, as it did in the run (same state, same stamp)
    assert len(heard) == 50
    for t in heard:
        assert t in answered
    first = min(heard)
    assert heard[first] == answered[first]  # step 0: no history in the controller's estimator yet


def test_a_client_without_analysis_topics_delays_the_recording_by_optional_topics_wait(
    ros_context, start_node, tmp_path
):
    """A stranger's controller publishes only control/wrench: the recorder subscribes odometry
    (which starts the plant) once that is matched plus optional_topics_wait, not after
    startup_timeout; control/analysis is not in the bag."""
    stand_in = StandIn(ros_context)
    controller = stand_in.node("controller")
    wrench = controller.create_publisher(WrenchStamped, "control/wrench", 10)  # default QoS
    bag = tmp_path / "bag"
    params = {"output_dir": str(bag), "clients": ["controller"], "startup_timeout": 120.0}
    recorder = start_node("recorder", params | {"optional_topics_wait": 0.5})
    try:
        started = time.monotonic()
        # within 60 s, half of startup_timeout: the analysis topic was not awaited
        assert stand_in.spin_until(lambda: stand_in.odom.get_subscription_count() > 0, 60.0), (
            recorder.last_lines()
        )
        waited = time.monotonic() - started
        for k in range(20):
            stand_in.step(k)
            wrench.publish(make_wrench([float(k), 0, 0, 0, 0, 0], ns_to_stamp(k * DT)))
        stand_in.spin_for(1.0)
        assert recorder.stop() == 0
    finally:
        stand_in.close()
    assert "no publisher after" in recorder.log_path.read_text()  # named, as recorded anyway
    recorded = read_bag(bag)
    assert len(recorded["/ship/control/wrench"]) == 20
    assert "/ship/control/analysis" not in recorded
    print(f"odometry subscribed {waited:.2f} s after the recorder started")
