"""frames: /tf, /tf_static and the markers a bag carries for REP-103 viewers (ROS-free)."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from ship_plant.kinematics import Rzyx, euler_to_quaternion, quaternion_to_euler
from ship_plant.vessel import load_vessel
from ship_recorder import frames

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types


def odometry_cdr(
    position,
    quaternion_wxyz,
    stamp_ns=1_230_000_000,
    frame="world_ned",
    child="base_link_frd",
    little_endian=True,
) -> bytes:
    w, x, y, z = quaternion_wxyz
    pose = T["geometry_msgs/msg/Pose"](
        T["geometry_msgs/msg/Point"](*position), T["geometry_msgs/msg/Quaternion"](x, y, z, w)
    )
    twist = T["geometry_msgs/msg/Twist"](
        T["geometry_msgs/msg/Vector3"](1.0, 2.0, 3.0), T["geometry_msgs/msg/Vector3"](4.0, 5.0, 6.0)
    )
    msg = T["nav_msgs/msg/Odometry"](
        header=T["std_msgs/msg/Header"](
            T["builtin_interfaces/msg/Time"](stamp_ns // 10**9, stamp_ns % 10**9), frame
        ),
        child_frame_id=child,
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose, np.arange(36.0)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist, np.arange(36.0)),
    )
    return TS.serialize_cdr(msg, "nav_msgs/msg/Odometry", little_endian=little_endian)


def tree(*tf_messages) -> dict:
    out = {}
    for msg in tf_messages:
        for t in msg.transforms:
            out[t.child_frame_id] = (t.header.frame_id, frames.transform_matrix(t.transform))
    return out


def random_pose(rng):
    position = rng.uniform(-100, 100, 3)
    euler = rng.uniform([-np.pi, -np.pi / 2 + 1e-3, -np.pi], [np.pi, np.pi / 2 - 1e-3, np.pi])
    return position, euler, euler_to_quaternion(*euler)


@pytest.mark.parametrize(
    "frame,child", [("world_ned", "base_link_frd"), ("", "b"), ("ab", "abc"), ("w" * 7, "x" * 9)]
)
@pytest.mark.parametrize("little_endian", [True, False])
def test_tf_from_odometry_is_the_odometry_pose(frame, child, little_endian):
    rng = np.random.default_rng(len(frame) + 10 * len(child))
    position, _, q = random_pose(rng)
    raw = frames.tf_from_odometry(odometry_cdr(position, q, 987_654_321_012, frame, child, little_endian))
    msg = TS.deserialize_cdr(raw, frames.TF_MSGTYPE)
    assert len(msg.transforms) == 1
    t = msg.transforms[0]
    assert (t.header.stamp.sec, t.header.stamp.nanosec) == (987, 654_321_012)
    assert (t.header.frame_id, t.child_frame_id) == (frame, child)
    tr, rot = t.transform.translation, t.transform.rotation
    assert [tr.x, tr.y, tr.z] == list(position)
    assert [rot.w, rot.x, rot.y, rot.z] == list(q)
    if little_endian:  # the fast path writes exactly what the typestore would (zero padding)
        assert raw == TS.serialize_cdr(msg, frames.TF_MSGTYPE)


def test_chain_world_to_base_link_is_the_pose_in_enu_flu():
    """world -> world_ned -> base_link_frd -> base_link equals the odometry pose converted by hand:
    ENU position (y, x, -z); FLU attitude roll phi, pitch -theta, yaw pi/2 - psi."""
    rng = np.random.default_rng(7)
    static = TS.deserialize_cdr(frames.tf_static_message(), frames.TF_MSGTYPE)
    for _ in range(200):
        position, (phi, theta, psi), q = random_pose(rng)
        tf = TS.deserialize_cdr(frames.tf_from_odometry(odometry_cdr(position, q)), frames.TF_MSGTYPE)
        pose = frames.chain(tree(static, tf), "world", "base_link")
        np.testing.assert_allclose(pose[:3, 3], [position[1], position[0], -position[2]], atol=1e-12)
        np.testing.assert_allclose(pose[:3, :3], Rzyx(phi, -theta, np.pi / 2 - psi), atol=1e-12)
        np.testing.assert_allclose(quaternion_to_euler(q), [phi, theta, psi], atol=1e-9)
        np.testing.assert_allclose(
            frames.enu_flu_pose(position, q), pose, atol=1e-9
        )  # what the bag test uses


def test_upright_ship_heading_north_looks_up_and_north_in_enu():
    static = TS.deserialize_cdr(frames.tf_static_message(), frames.TF_MSGTYPE)
    tf = TS.deserialize_cdr(
        frames.tf_from_odometry(odometry_cdr([1.0, 2.0, 0.5], [1, 0, 0, 0])), frames.TF_MSGTYPE
    )
    pose = frames.chain(tree(static, tf), "world", "base_link")
    np.testing.assert_allclose(pose[:3, 0], [0, 1, 0], atol=1e-15)  # forward = north = ENU y
    np.testing.assert_allclose(pose[:3, 2], [0, 0, 1], atol=1e-15)  # FLU up = ENU up
    np.testing.assert_allclose(pose[:3, 3], [2.0, 1.0, -0.5], atol=1e-15)  # 0.5 m down is z = -0.5 m


def test_tf_static_names_the_px4_frames():
    msg = TS.deserialize_cdr(frames.tf_static_message("world_ned", "base_link_frd", 5), frames.TF_MSGTYPE)
    pairs = [(t.header.frame_id, t.child_frame_id) for t in msg.transforms]
    assert pairs == [("world", "world_ned"), ("base_link_frd", "base_link")]
    assert all(t.header.stamp.nanosec == 5 for t in msg.transforms)
    assert frames.enu_frame_id("map_ned") == "map" and frames.enu_frame_id("w") == "w_enu"
    assert frames.flu_frame_id("base_link_frd") == "base_link" and frames.flu_frame_id("b") == "b_flu"
    ned_in_enu = frames.transform_matrix(msg.transforms[0].transform)[:3, :3]
    np.testing.assert_allclose(ned_in_enu, [[0, 1, 0], [1, 0, 0], [0, 0, -1]], atol=1e-15)
    flu_in_frd = frames.transform_matrix(msg.transforms[1].transform)[:3, :3]
    np.testing.assert_allclose(flu_in_frd, np.diag([1, -1, -1]), atol=1e-15)


def test_chain_names_a_missing_link():
    with pytest.raises(KeyError, match="stuck at 'a'"):
        frames.chain({}, "world", "a")


def test_static_messages_decode_with_rosbags():
    vessel = load_vessel()
    messages = frames.static_messages("/ship2", "x**2 - y", vessel, start_xy=(3.095, 9.0), stamp_ns=0)
    assert [(t, m) for t, m, _ in messages] == [
        ("/tf_static", frames.TF_MSGTYPE),
        ("/ship2/visualization/hull", frames.MARKER_MSGTYPE),
        ("/ship2/visualization/path", frames.MARKER_MSGTYPE),
    ]
    assert set(frames.frame_topics("/ship2")) == {t for t, _, _ in messages} | {"/tf"}
    hull = TS.deserialize_cdr(messages[1][2], frames.MARKER_MSGTYPE)
    assert (hull.header.frame_id, hull.type, hull.frame_locked) == ("base_link_frd", frames.LINE_LIST, True)
    p = np.array([[q.x, q.y, q.z] for q in hull.points])
    assert len(p) % 2 == 0
    np.testing.assert_allclose([p[:, 0].min(), p[:, 0].max()], [-9.0, 9.0])  # L = 18 m, CO midships
    np.testing.assert_allclose(p[:, 1].max() - p[:, 1].min(), vessel["beam_overall"], atol=1e-4)  # 6.19 m
    np.testing.assert_allclose([p[:, 2].min(), p[:, 2].max()], [0.0, vessel["draught"]])  # FRD: keel down
    path = TS.deserialize_cdr(messages[2][2], frames.MARKER_MSGTYPE)
    assert (path.header.frame_id, path.type, path.frame_locked) == ("world_ned", frames.LINE_STRIP, False)
    assert path.scale.x > 0 and path.color.a == 1.0


def test_path_marker_points_lie_on_the_path():
    path = TS.deserialize_cdr(frames.path_marker("x**2 - y", (3.095, 9.0)), frames.MARKER_MSGTYPE)
    p = np.array([[q.x, q.y, q.z] for q in path.points])
    assert len(p) > 100
    assert np.abs(p[:, 0] ** 2 - p[:, 1]).max() < 1e-9  # m^2: on y = x^2 after the Newton steps
    assert np.all(p[:, 2] == 0.0)
    assert p[:, 1].min() < 0.01 and p[:, 1].max() > 45  # m: through the vertex, up to the grid's edge (49 m)
    assert np.all(np.abs(p[:, :2] - [3.095, 9.0]) <= 40.0 + 1e-9)
    step = np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1)
    assert step.max() < 0.5  # m: consecutive points, no jump across the grid


def test_path_of_several_pieces_is_a_line_list():
    """A circle of radius 5 m in a grid of +-4 m: four arcs at the corners, one LINE_LIST."""
    raw = frames.path_marker("x**2 + y**2 - 25", (0.0, 0.0), half_width_m=4.0, spacing_m=0.1)
    msg = TS.deserialize_cdr(raw, frames.MARKER_MSGTYPE)
    p = np.array([[q.x, q.y] for q in msg.points])
    assert msg.type == frames.LINE_LIST and len(p) % 2 == 0
    np.testing.assert_allclose(np.hypot(p[:, 0], p[:, 1]), 5.0, atol=1e-9)
    assert np.linalg.norm(p[1::2] - p[::2], axis=1).max() < 0.2  # m: segments, none joining two arcs
    assert len(frames.path_points("x**2 + y**2 - 25", (0.0, 0.0), 4.0, 0.1)) == 4


def test_path_ignores_attitude_and_time_and_refuses_velocity_constraints():
    p = frames.path_points("x - 2 + phi + t", (0.0, 0.0), half_width_m=3.0)
    np.testing.assert_allclose(np.concatenate(p)[:, 0], 2.0, atol=1e-12)
    with pytest.raises(ValueError, match="velocity-level"):
        frames.path_points("u - 1", (0.0, 0.0))
    with pytest.raises(ValueError, match="path"):
        frames.static_messages(path_expression="x**2 - nonsense")


def test_no_path_marker_without_an_expression():
    topics = [t for t, _, _ in frames.static_messages("/ship")]
    assert topics == ["/tf_static", "/ship/visualization/hull"]


def test_bag_frames_writes_static_messages_once_then_a_transform_per_odometry():
    bag_frames = frames.BagFrames("/ship", "x**2 - y")
    assert bag_frames.topics == frames.frame_topics("/ship")
    assert set(bag_frames.qos) == set(bag_frames.topics)
    raw = odometry_cdr([3.095, 9.0, 0.0], [1.0, 0.0, 0.0, 0.0], 0)
    odom = TS.deserialize_cdr(raw, "nav_msgs/msg/Odometry")
    first = bag_frames.on_odometry(raw, odom)
    assert [t for t, _ in first] == [
        "/tf_static",
        "/ship/visualization/hull",
        "/ship/visualization/path",
        "/tf",
    ]
    second = bag_frames.on_odometry(raw, odom)
    assert [t for t, _ in second] == ["/tf"] and second[0][1] == first[-1][1] == frames.tf_from_odometry(raw)
    assert "/ship/visualization/path" not in frames.BagFrames("/ship").topics
    with pytest.raises(ValueError, match="path"):
        frames.BagFrames("/ship", "x**2 -")


def test_a_path_checked_before_is_not_parsed_again_at_start(tmp_path, monkeypatch):
    """The recorder's start: a pass is remembered, a failure is not (no sympy for a known path)."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    frames.check_path_expression("x**2 - y")
    assert frames.checked_path_file("x**2 - y").exists()
    with pytest.raises(ValueError):
        frames.check_path_expression("x**2 -")
    assert not frames.checked_path_file("x**2 -").exists()

    def parse(_):
        raise AssertionError("parsed again")

    monkeypatch.setattr(frames, "path_function", parse)
    frames.check_path_expression("x**2 - y")
    assert "/ship/visualization/path" in frames.BagFrames("/ship", "x**2 - y").topics
