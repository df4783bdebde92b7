"""The recorder's bag survives its process: killed with -9 mid-run, or writing onto a full disk."""

from __future__ import annotations

import resource
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from lockstep_client import when_clock_passes
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray

from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario
from ship_graph.lifecycle import spin_until
from ship_graph.messages import ns_to_stamp
from ship_graph.topics import ACCEPTED_WRENCHES_TOPIC, WRITER_QOS
from ship_recorder.bag_recovery import recover_bag
from ship_recorder.frames import frame_topics
from ship_recorder.recorder_node import EXIT_BAG_ERROR
from ship_recorder.run_topics import PUBLISHED_BY, resolve

NS = 1_000_000_000


def _bag_stamps(bag):
    """topic -> sorted bag times, read by rosbags (decoding every message) and checked against mcap."""
    stamps: dict[str, list[int]] = {}
    with AnyReader([bag]) as reader:
        for connection, t, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            stamps.setdefault(connection.topic, []).append(t)
    with Reader(bag) as reader:
        assert sum(1 for _ in reader.messages()) == sum(map(len, stamps.values()))
    (mcap_file,) = bag.glob("*.mcap")
    with open(mcap_file, "rb") as f:
        reader = make_reader(f)
        by_topic: dict[str, int] = {}
        for _, channel, _ in reader.iter_messages():
            by_topic[channel.topic] = by_topic.get(channel.topic, 0) + 1
    assert by_topic == {topic: len(s) for topic, s in stamps.items()}
    return {topic: sorted(s) for topic, s in stamps.items()}


# the topics of a run of the plant and its two clients (no sensors, no estimator)
RUN_TOPICS = {resolve(t) for node in ("plant", "controller", "disturbance") for t in PUBLISHED_BY[node]}


def test_recorder_killed_mid_run_is_reported_and_its_bag_recovered(tmp_path):
    killed_at = []

    def kill_later(processes, domain_id):
        def kill(_node, _executor) -> None:  # when the run's /clock passes 20 s of simulated time
            processes["recorder"].popen.kill()
            killed_at.append(20)

        when_clock_passes(domain_id, 20, kill, timeout=120.0)

    out = tmp_path / "run"
    result = run(load_scenario("paper_uncertain_compensated"), out, duration=30.0, on_started=kill_later)
    assert killed_at, "the run's /clock never passed 20 s"
    assert not result.ok and "recorder" in result.failures, result.failures
    assert "SIGKILL" in result.failures["recorder"] or "-9" in result.failures["recorder"]
    assert result.recovered is not None and "recovered" in result.recovered
    assert "recovered" in result.failures["recorder"]  # the user is told
    bag = out / "bag"
    assert (bag / "metadata.yaml").exists() and not list(bag.glob("*.unfinished"))
    stamps = _bag_stamps(bag)
    frame_stamps = {t: stamps.pop(t) for t in frame_topics("/ship")}  # the recorder's own (test_frames_bag)
    assert frame_stamps["/tf"] == stamps["/ship/odom"]
    assert set(stamps) == RUN_TOPICS, sorted(stamps)  # every topic of the run
    # What was on disk is whole: each topic from step 0 to its last, without a hole.  How far
    # that goes depends on how far the recorder lagged and on its open chunk (up to 1 s of wall
    # time, 3-10 s simulated here): at least the first 5 s.
    assert len(stamps["/ship/odom"]) >= 501, len(stamps["/ship/odom"])
    for topic, times in stamps.items():
        # /diagnostics and the plant's accepted wrenches: once a simulated second
        period = NS if topic in ("/diagnostics", "/ship/plant/accepted_wrenches") else NS // 100
        steps = sorted(set(times))  # (the plant's and the controller's /diagnostics share stamps)
        assert steps == [k * period for k in range(len(steps))], topic
    assert max(max(t) for t in stamps.values()) < 30 * NS  # it did not run to the end


def _plant_stand_in(context):
    """A test node publishing odom, /clock and /diagnostics as the plant does (its QoS)."""
    node = rclpy.create_node("plant", namespace="/ship", context=context)
    pubs = {
        "odom": node.create_publisher(Odometry, "odom", WRITER_QOS),
        "clock": node.create_publisher(Clock, "/clock", WRITER_QOS),
        "diagnostics": node.create_publisher(DiagnosticArray, "/diagnostics", WRITER_QOS),
        "accepted": node.create_publisher(Float64MultiArray, ACCEPTED_WRENCHES_TOPIC, WRITER_QOS),
    }
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    return node, executor, pubs


def _publish_steps(pubs, first: int, count: int, dt_ns: int = NS // 100) -> None:
    for k in range(first, first + count):
        stamp = ns_to_stamp(k * dt_ns)
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = "world_ned"
        odom.pose.pose.position.x = float(k)
        pubs["odom"].publish(odom)
        pubs["clock"].publish(Clock(clock=stamp))


def test_full_disk_ends_the_recorder_with_one_clear_error_and_the_bag_recoverable(
    ros_context, start_node, tmp_path
):
    node, executor, pubs = _plant_stand_in(ros_context)
    bag = tmp_path / "bag"
    recorder = start_node("recorder", {"output_dir": str(bag), "clients": [], "startup_timeout": 20.0})
    try:
        odom_sub_seen = lambda: pubs["odom"].get_subscription_count() > 0  # noqa: E731
        assert spin_until(executor, odom_sub_seen, 30.0), recorder.last_lines()
        _publish_steps(pubs, 0, 300)  # 3 s of bag time: 3 chunks on disk by the 1 s span bound
        mcap_file = bag / "bag_0.mcap"
        spin_until(executor, lambda: mcap_file.exists() and mcap_file.stat().st_size > 150_000, 20.0)
        time.sleep(0.5)
        kept = mcap_file.stat().st_size
        assert kept > 150_000
        # the disk fills up: the recorder's files may not grow beyond 100 kB more
        resource.prlimit(recorder.popen.pid, resource.RLIMIT_FSIZE, (kept + 100_000, kept + 100_000))
        _publish_steps(pubs, 300, 3000)  # 30 s more, about 2.2 MB
        code = recorder.wait(60.0)
        assert code == EXIT_BAG_ERROR, recorder.last_lines(30)
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
    log = recorder.log_path.read_text()
    errors = [line for line in log.splitlines() if "[ERROR]" in line]
    assert len(errors) == 1, log
    assert str(mcap_file) in errors[0] and "File too large" in errors[0], errors[0]
    assert "ship-sim recover" in errors[0]
    assert "Traceback" not in log
    assert not (bag / "metadata.yaml").exists()

    report = recover_bag(bag)
    assert report.bytes_dropped >= 0 and report.bytes_on_disk <= kept + 100_000
    stamps = _bag_stamps(bag)
    # everything on disk before the disk filled is there: the first 3 s, step by step, and more
    for topic in ("/ship/odom", "/clock"):
        assert stamps[topic][:300] == [k * NS // 100 for k in range(300)], topic
        assert report.messages[topic] == len(stamps[topic]) >= 300


def test_sqlite3_bag_of_a_killed_recorder_keeps_what_was_committed(ros_context, start_node, tmp_path):
    node, executor, pubs = _plant_stand_in(ros_context)
    bag = tmp_path / "bag"
    params = {"output_dir": str(bag), "clients": [], "startup_timeout": 20.0, "storage": "sqlite3"}
    recorder = start_node("recorder", params)
    try:
        assert spin_until(executor, lambda: pubs["odom"].get_subscription_count() > 0, 30.0), (
            recorder.last_lines()
        )
        _publish_steps(pubs, 0, 300)
        for pub in pubs.values():  # every message delivered to the recorder's readers
            assert pub.wait_for_all_acked(Duration(seconds=30.0))
        executor_wait = time.monotonic() + 4.0  # the recorder takes them, then its 1 s commit period
        spin_until(executor, lambda: time.monotonic() > executor_wait, 5.0)
        recorder.popen.kill()
        assert recorder.wait(10.0) == -9
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
    assert not (bag / "metadata.yaml").exists()
    report = recover_bag(bag)
    assert report.storage == "sqlite3" and report.messages["/ship/odom"] == 300
    with AnyReader([bag]) as reader:
        odom = [t for c, t, _ in reader.messages() if c.topic == "/ship/odom"]
    assert odom == [k * NS // 100 for k in range(300)]


def test_messages_a_publisher_let_go_before_the_recorder_got_them_are_counted_in_the_bag(
    ros_context, start_node, tmp_path
):
    # A stranger's controller with ROS's default QoS (keep-last 10) outruns a recorder that gets
    # no CPU (stopped here; under load it is slow): the writer lets the oldest go before they are
    # delivered.  DDS tells the reader; the recorder logs it and writes the count into the bag.
    import json
    import os
    import signal

    import yaml
    from geometry_msgs.msg import WrenchStamped

    from ship_graph.topics import LOST_MESSAGES_KEY

    bag = tmp_path / "bag"
    recorder = start_node(
        "recorder", {"output_dir": str(bag), "clients": ["controller"], "startup_timeout": 0.5}
    )
    node = rclpy.create_node("controller", namespace="/ship", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    sent = 3000
    try:
        pub = node.create_publisher(WrenchStamped, "control/wrench", 10)
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0, 30.0), recorder.last_lines()
        msg = WrenchStamped()
        msg.header.frame_id = "base_link_frd"
        spin_until(executor, lambda: False, 1.0)  # the recorder's end of the match, too
        os.kill(recorder.popen.pid, signal.SIGSTOP)
        try:
            for k in range(sent):
                msg.header.stamp = ns_to_stamp(k * NS // 100)
                msg.wrench.force.x = float(k)
                pub.publish(msg)
        finally:
            os.kill(recorder.popen.pid, signal.SIGCONT)
        # the reader learns which it will never get from the writer's next heartbeat (Fast DDS's
        # default period: 3 s; a writer that leaves before it leaves that news untold)
        spin_until(executor, lambda: False, 4.0)
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
    assert recorder.stop() == 0, recorder.last_lines(30)
    custom = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["custom_data"]
    lost = json.loads((custom or {}).get(LOST_MESSAGES_KEY, "{}")).get("/ship/control/wrench", 0)
    written = len(_bag_stamps(bag)["/ship/control/wrench"])
    # DDS tells of a loss as the writer's heartbeats reveal it: at most all that are missing
    assert 0 < lost <= sent - written and written >= 10, (written, lost, recorder.log_path.read_text())
    log = recorder.log_path.read_text()
    assert "/ship/control/wrench" in log and "lost before they reached the recorder" in log, log
    assert f"lost before they reached it (gaps in the bag): /ship/control/wrench {lost}" in log, log
