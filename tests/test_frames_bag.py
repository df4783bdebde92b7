"""A run's bag carries /tf, /tf_static and the markers: REP-103 viewers show the ship upright (real DDS).

The bag's MCAP file is read with the mcap library, as Foxglove reads it, and decoded with
rosbags: for every odometry message the chain world -> world_ned -> base_link_frd ->
base_link at its stamp is the odometry pose in ENU/FLU.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario
from ship_recorder import frames

TS = get_typestore(Stores.ROS2_JAZZY)


@pytest.fixture(scope="module")
def bag_messages(tmp_path_factory):
    out = tmp_path_factory.mktemp("frames") / "run"
    result = run(load_scenario("paper_nominal"), out, duration=3.0)
    assert result.ok, result.failures
    (path,) = (out / "bag").glob("*.mcap")
    messages: dict[str, list] = {}
    with path.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            decoded = TS.deserialize_cdr(message.data, schema.name)
            messages.setdefault(channel.topic, []).append((message.log_time, decoded))
    return messages


def stamp(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def test_every_odometry_has_its_transform_and_the_chain_is_the_pose_in_enu_flu(bag_messages):
    odometry = bag_messages["/ship/odom"]
    assert len(odometry) == 301  # 0 .. 3 s at dt = 0.01 s
    ((_, static),) = bag_messages["/tf_static"]
    tf_at = {}
    for log_time, msg in bag_messages["/tf"]:
        (t,) = msg.transforms
        assert log_time == stamp(t.header)
        tf_at[stamp(t.header)] = t
    assert len(tf_at) == len(bag_messages["/tf"]) == len(odometry)
    moved = 0.0
    for _, odom in odometry:
        t = tf_at[stamp(odom.header)]
        assert (t.header.frame_id, t.child_frame_id) == (odom.header.frame_id, odom.child_frame_id)
        tree = {
            s.child_frame_id: (s.header.frame_id, frames.transform_matrix(s.transform))
            for s in static.transforms
        }
        tree[t.child_frame_id] = (t.header.frame_id, frames.transform_matrix(t.transform))
        pose = frames.chain(tree, "world", "base_link")
        p, q = odom.pose.pose.position, odom.pose.pose.orientation
        np.testing.assert_allclose(
            pose, frames.enu_flu_pose([p.x, p.y, p.z], [q.w, q.x, q.y, q.z]), atol=1e-12
        )
        moved = max(moved, abs(p.y - odometry[0][1].pose.pose.position.y))
    assert moved > 1e-3  # m: the ship moved, the check compared more than one pose


def test_static_transforms_and_markers_are_there_at_the_start(bag_messages):
    first = bag_messages["/ship/odom"][0][0]
    ((t_static, static),) = bag_messages["/tf_static"]
    assert t_static <= first
    assert [(s.header.frame_id, s.child_frame_id) for s in static.transforms] == [
        ("world", "world_ned"),
        ("base_link_frd", "base_link"),
    ]
    ((t_hull, hull),) = bag_messages["/ship/visualization/hull"]
    ((t_path, path),) = bag_messages["/ship/visualization/path"]
    assert t_hull <= first and t_path <= first
    assert (hull.header.frame_id, hull.type, hull.frame_locked) == ("base_link_frd", frames.LINE_LIST, True)
    assert (path.header.frame_id, path.type) == ("world_ned", frames.LINE_STRIP)
    xy = np.array([[p.x, p.y] for p in path.points])
    assert len(xy) > 100 and np.abs(xy[:, 0] ** 2 - xy[:, 1]).max() < 1e-9  # on y = x^2 (m)
    start = bag_messages["/ship/odom"][0][1].pose.pose.position
    assert np.hypot(xy[:, 0] - start.x, xy[:, 1] - start.y).min() < 0.1  # m: the paper starts near the path


def test_the_foxglove_layout_names_only_topics_of_the_bag(bag_messages):
    layout = json.loads(frames.foxglove_layout_path().read_text())
    assert frames.layout_topics(layout) <= set(bag_messages)
