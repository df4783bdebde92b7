"""Analysis of a bag polluted by strangers: only what the plant applied counts (no DDS).

Two bags written with rosbags (version 9, MCAP, as the recorder writes them): a clean
run, and the same run with bad messages among the good ones.  Metrics of the polluted
bag equal those of the clean one, and what was skipped is counted exactly.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from ship_analysis.analysis import metrics, plot_runs, read_bag, write_metrics
from ship_plant.kinematics import euler_to_quaternion

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types
STEPS = 300
DT_NS = 10_000_000  # 0.01 s
BIG_NS = (2**31 - 1) * 1_000_000_000  # the largest stamp an int32 sec holds, about 2.1e9 s
ODOM, CONTROL, DISTURBANCE = "/ship/odom", "/ship/control/wrench", "/ship/disturbance/wrench"
# the analysis parts, one message per node and step (Q^c, Q^u, constraint errors; wind, waves)
ANALYSIS, ENVIRONMENT = "/ship/control/analysis", "/ship/disturbance/analysis"
TYPES = {
    ODOM: "nav_msgs/msg/Odometry",
    CONTROL: "geometry_msgs/msg/WrenchStamped",
    ANALYSIS: "std_msgs/msg/Float64MultiArray",
    DISTURBANCE: "geometry_msgs/msg/WrenchStamped",
    ENVIRONMENT: "std_msgs/msg/Float64MultiArray",
}
AXES = ("fx", "fy", "fz", "mx", "my", "mz")
CONTROLLER_LABELS = ["stamp_s", *(f"{p}_{c}" for p in ("constraint", "uncertainty") for c in AXES)]
CONTROLLER_LABELS += ["roll", "roll_rate", "path", "path_rate"]
DISTURBANCE_LABELS = ["stamp_s", *(f"{p}_{c}" for p in ("wind", "wave") for c in AXES)]


def header(stamp_ns: int, frame_id: str):
    return T["std_msgs/msg/Header"](
        T["builtin_interfaces/msg/Time"](stamp_ns // 10**9, stamp_ns % 10**9), frame_id
    )


def odom(stamp_ns: int, k: float, nan: bool = False, frames=("world_ned", "base_link_frd")) -> bytes:
    V, P, Q = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
    w, x, y, z = euler_to_quaternion(0.1 * math.exp(-k / 50), 0.0, 0.3)
    px = math.nan if nan else 3.095 + 0.01 * k
    msg = T["nav_msgs/msg/Odometry"](
        header=header(stamp_ns, frames[0]),
        child_frame_id=frames[1],
        pose=T["geometry_msgs/msg/PoseWithCovariance"](
            T["geometry_msgs/msg/Pose"](P(px, 9.0 + 0.02 * k, 0.0), Q(x, y, z, w)), np.zeros(36)
        ),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            T["geometry_msgs/msg/Twist"](V(1.0, 2.0, 0.0), V(0.0, 0.0, 0.1)), np.zeros(36)
        ),
    )
    return bytes(TS.serialize_cdr(msg, TYPES[ODOM]))


def wrench(stamp_ns: int, values, frame_id: str = "base_link_frd") -> bytes:
    V = T["geometry_msgs/msg/Vector3"]
    msg = T["geometry_msgs/msg/WrenchStamped"](
        header(stamp_ns, frame_id), T["geometry_msgs/msg/Wrench"](V(*values[:3]), V(*values[3:]))
    )
    return bytes(TS.serialize_cdr(msg, "geometry_msgs/msg/WrenchStamped"))


def multiarray(labels: list[str], values) -> bytes:
    n = len(labels)
    dim = T["std_msgs/msg/MultiArrayDimension"](",".join(labels), n, n)
    msg = T["std_msgs/msg/Float64MultiArray"](
        T["std_msgs/msg/MultiArrayLayout"]([dim], 0), np.array(values, dtype=float)
    )
    return bytes(TS.serialize_cdr(msg, "std_msgs/msg/Float64MultiArray"))


def analysis(stamp_s: float, qc, qu, errors) -> bytes:
    return multiarray(CONTROLLER_LABELS, [stamp_s, *qc, *qu, *errors])


def environment(stamp_s: float, wind, wave) -> bytes:
    return multiarray(DISTURBANCE_LABELS, [stamp_s, *wind, *wave])


ZERO = np.zeros(6)


def good(k: int) -> dict[str, bytes]:
    t = k * DT_NS
    base = np.array([1.0, -2.0, 3.0, -4.0, 5.0, -6.0]) * 1e3 * math.cos(0.05 * k)
    return {
        ODOM: odom(t, k),
        CONTROL: wrench(t, base + 7.0),
        ANALYSIS: analysis(
            k * 0.01,
            base,
            np.full(6, 7.0),
            [0.1 * math.exp(-k / 50), -0.002 * math.exp(-k / 50), math.exp(-k / 80), -0.01],
        ),
        DISTURBANCE: wrench(t, -0.1 * base),
        ENVIRONMENT: environment(k * 0.01, -0.03 * base, -0.07 * base),
    }


# (written just before the good messages of step k, or after them) -> (topic, log time, CDR)
def pollution() -> tuple[dict[int, list], dict[int, list], dict[str, dict[str, int]]]:
    before = {
        3: [(ODOM, 3 * DT_NS, odom(3 * DT_NS, 99, nan=True))],
        5: [(CONTROL, 5 * DT_NS, wrench(5 * DT_NS, [math.nan, 0, 0, 0, 0, 0]))],
        10: [(CONTROL, 10 * DT_NS, wrench(10 * DT_NS, [0, 0, 0, math.inf, 0, 0]))],
        12: [(CONTROL, 12 * DT_NS, wrench(12 * DT_NS, [1e300, 0, 0, 0, 0, 0]))],
        14: [(CONTROL, 14 * DT_NS, wrench(14 * DT_NS, [1e8 * 1.5, 0, 0, 0, 0, 0]))],  # 1.5e8 N > 1e8 N
        20: [(CONTROL, 20 * DT_NS, wrench(20 * DT_NS, [1.0] * 6, frame_id="world_ned"))],
        30: [(ANALYSIS, 30 * DT_NS, analysis(0.30, ZERO, ZERO, [math.nan, 0, 0, 0]))],
        50: [(ENVIRONMENT, 50 * DT_NS, environment(0.50, [2e8, 0, 0, 0, 0, 0], ZERO))],  # 2e8 N > 1e8 N
        60: [(ENVIRONMENT, 60 * DT_NS, multiarray(DISTURBANCE_LABELS[:7], [0.60, *ZERO]))],  # not the labels
        61: [(ENVIRONMENT, 61 * DT_NS, multiarray(DISTURBANCE_LABELS, [0.61, *ZERO]))],  # data too short
    }
    after = {
        7: [
            (CONTROL, 7 * DT_NS, wrench(7 * DT_NS, [5e7] * 6)),
            (DISTURBANCE, 7 * DT_NS, wrench(7 * DT_NS, [1.0] * 6)),
        ],
        8: [(ANALYSIS, 8 * DT_NS, analysis(0.08, ZERO, ZERO, [5.0, 5.0, 5.0, 5.0]))],
        40: [
            (CONTROL, 40 * DT_NS + 5_000_000, wrench(40 * DT_NS + 5_000_000, [1.0] * 6)),  # between steps
            (CONTROL, 40 * DT_NS, wrench(40 * DT_NS + 1, [1.0] * 6)),  # 1 ns off
            (CONTROL, 40 * DT_NS, wrench(40 * DT_NS, [0, math.nan, 0, 0, 0, 0], frame_id="x")),  # frame first
            (ODOM, 40 * DT_NS + 5_000_000, odom(40 * DT_NS + 5_000_000, 40.5, nan=True)),
            (ODOM, 40 * DT_NS, odom(40 * DT_NS, 77)),  # a second odometry of step 40
            (ODOM, 41 * DT_NS - 1, odom(41 * DT_NS - 1, 40.9, frames=("map", "base_link_frd"))),
            (ANALYSIS, 40 * DT_NS + 5_000_000, analysis(0.405, ZERO, ZERO, [1.0, 1.0, 1.0, 1.0])),
        ],
        STEPS - 1: [
            (CONTROL, BIG_NS, wrench(BIG_NS, [1.0] * 6)),
            (DISTURBANCE, BIG_NS, wrench(BIG_NS, [1.0] * 6)),
            (ANALYSIS, BIG_NS, analysis(BIG_NS / 1e9, ZERO, [math.nan] * 6, [0.0] * 4)),
        ],
    }
    skipped = {
        CONTROL: {
            "beyond_max_abs_wrench": 2,
            "duplicate": 1,
            "no_matching_step": 3,
            "non_finite": 2,
            "wrong_frame_id": 2,
        },
        DISTURBANCE: {"duplicate": 1, "no_matching_step": 1},
        ODOM: {"duplicate": 1, "non_finite": 2, "wrong_frame_id": 1},
        ANALYSIS: {"duplicate": 1, "no_matching_step": 1, "non_finite": 2},
        ENVIRONMENT: {"beyond_max_abs_wrench": 1, "malformed": 2},
    }
    return before, after, skipped


def write_bag(path, polluted: bool) -> None:
    before, after, _ = pollution() if polluted else ({}, {}, None)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {
            topic: writer.add_connection(topic, msgtype, typestore=TS) for topic, msgtype in TYPES.items()
        }
        for k in range(STEPS):
            for topic, t, raw in before.get(k, []):
                writer.write(connections[topic], t, raw)
            for topic, raw in good(k).items():
                writer.write(connections[topic], k * DT_NS, raw)
            for topic, t, raw in after.get(k, []):
                writer.write(connections[topic], t, raw)


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("bags")
    write_bag(root / "clean" / "bag", polluted=False)
    write_bag(root / "polluted" / "bag", polluted=True)
    return root / "clean" / "bag", root / "polluted" / "bag"


def comparable(m: dict) -> dict:
    return {k: v for k, v in m.items() if k not in ("name", "messages", "skipped")}


def finite_numbers(value) -> bool:
    if isinstance(value, dict):
        return all(finite_numbers(v) for v in value.values())
    return not isinstance(value, float) or math.isfinite(value)


def test_polluted_bag_gives_the_clean_metrics(bags, tmp_path):
    clean, polluted = read_bag(bags[0]), read_bag(bags[1])
    assert clean.skipped == {}
    m_clean, m_polluted = metrics(clean), metrics(polluted)
    assert finite_numbers(m_polluted)
    assert comparable(m_polluted) == comparable(m_clean)
    assert m_clean["duration_s"] == pytest.approx((STEPS - 1) * 0.01)
    assert m_clean["control/wrench_norm"]["peak"] > 0 and "path_error" in m_clean
    # the bag's own counts include what was skipped
    assert m_polluted["messages"][CONTROL] == STEPS + sum(pollution()[2][CONTROL].values())
    saved = json.loads(write_metrics(polluted, tmp_path).read_text())
    assert saved["skipped"] == pollution()[2]


def test_skipped_counts_are_exact(bags):
    assert read_bag(bags[1]).skipped == pollution()[2]


def test_first_valid_wrench_of_a_step_is_the_one_used(bags):
    run = read_bag(bags[1])
    control = run.wrenches["control/wrench"]
    assert len(control.t) == STEPS
    np.testing.assert_array_equal(control.t, np.arange(STEPS) * DT_NS / 1e9)
    expected = np.array([1.0, -2.0, 3.0, -4.0, 5.0, -6.0]) * 1e3 * math.cos(0.05 * 7) + 7.0
    np.testing.assert_array_equal(control.values[7], expected)  # not the 5e7 N that came after it


def test_a_tighter_max_abs_wrench_skips_more(bags):
    run = read_bag(bags[0], max_abs_wrench=6e3)  # N, N m: the largest good component is 6.007e3
    assert run.skipped[CONTROL]["beyond_max_abs_wrench"] > 0


def test_figures_of_a_polluted_bag_have_the_run_time_axis(bags, tmp_path):
    run = read_bag(bags[1])
    last = (STEPS - 1) * 0.01  # s
    assert run.odom.t.max() == pytest.approx(last)
    assert max(s.t.max() for s in run.wrenches.values()) == pytest.approx(last)
    assert run.constraint_errors.t.max() == pytest.approx(last)
    import matplotlib.pyplot as plt

    seen = []
    original = plt.Figure.savefig

    def record(fig, *args, **kwargs):
        seen.extend(ax.get_xlim()[1] for ax in fig.axes if ax.get_xlabel() == "t (s)")
        return original(fig, *args, **kwargs)

    plt.Figure.savefig = record
    try:
        written = plot_runs([run], tmp_path)
    finally:
        plt.Figure.savefig = original
    assert len(written) >= 5
    assert seen and max(seen) < 2 * last  # s: no axis out to 2.1e9 s


def test_analysis_messages_are_read_into_the_wrench_series_and_the_errors(bags):
    run = read_bag(bags[1])
    for key in (
        "control/constraint_wrench",
        "control/uncertainty_wrench",
        "disturbance/wind_wrench",
        "disturbance/wave_wrench",
    ):
        np.testing.assert_array_equal(run.wrenches[key].t, np.arange(STEPS) * DT_NS / 1e9)
    for k in (8, 30, 50, 60):  # each after a polluted message of its step
        base = np.array([1.0, -2.0, 3.0, -4.0, 5.0, -6.0]) * 1e3 * math.cos(0.05 * k)
        np.testing.assert_array_equal(run.wrenches["control/constraint_wrench"].values[k], base)
        np.testing.assert_array_equal(run.wrenches["control/uncertainty_wrench"].values[k], np.full(6, 7.0))
        np.testing.assert_array_equal(run.wrenches["disturbance/wind_wrench"].values[k], -0.03 * base)
        np.testing.assert_array_equal(run.wrenches["disturbance/wave_wrench"].values[k], -0.07 * base)
        expected = [0.1 * math.exp(-k / 50), -0.002 * math.exp(-k / 50), math.exp(-k / 80), -0.01]
        np.testing.assert_array_equal(run.constraint_errors.values[k], expected)
    assert run.constraint_labels == ["roll", "roll_rate", "path", "path_rate"]


def test_a_bag_of_the_older_topics_reads_as_before(tmp_path):
    """Bags recorded before control/analysis and disturbance/analysis: one topic per part."""
    old = {
        "/ship/control/constraint_wrench": "geometry_msgs/msg/WrenchStamped",
        "/ship/disturbance/wind_wrench": "geometry_msgs/msg/WrenchStamped",
        "/ship/control/constraint_errors": "std_msgs/msg/Float64MultiArray",
    }
    with Writer(tmp_path / "bag", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {
            topic: writer.add_connection(topic, kind, typestore=TS) for topic, kind in (TYPES | old).items()
        }
        for k in range(STEPS):
            t = k * DT_NS
            messages = {
                ODOM: odom(t, k),
                CONTROL: wrench(t, np.full(6, 2.0)),
                DISTURBANCE: wrench(t, np.full(6, 3.0)),
                "/ship/control/constraint_wrench": wrench(t, np.full(6, 1.0)),
                "/ship/disturbance/wind_wrench": wrench(t, np.full(6, 4.0)),
                "/ship/control/constraint_errors": multiarray(
                    ["stamp_s", "roll", "roll_rate"], [k * 0.01, 0.5, -0.5]
                ),
            }
            for topic, raw in messages.items():
                writer.write(connections[topic], t, raw)
    run = read_bag(tmp_path / "bag")
    assert run.skipped == {}
    np.testing.assert_array_equal(run.wrenches["control/constraint_wrench"].values, np.ones((STEPS, 6)))
    np.testing.assert_array_equal(run.wrenches["disturbance/wind_wrench"].values, np.full((STEPS, 6), 4.0))
    assert run.constraint_labels == ["roll", "roll_rate"] and len(run.constraint_errors.t) == STEPS


def test_a_bag_with_gaps_says_how_many_messages_never_reached_the_recorder(tmp_path, bags):
    # the recorder writes DDS's count of messages lost before they reached it into metadata.yaml
    # (custom_data, ship_graph.topics.LOST_MESSAGES_KEY); the analysis carries it into the metrics
    gap = range(134, 151)  # 17 control wrenches that never reached the recorder
    with Writer(tmp_path / "bag", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {
            topic: writer.add_connection(topic, kind, typestore=TS) for topic, kind in TYPES.items()
        }
        for k in range(STEPS):
            for topic, raw in good(k).items():
                if not (topic == CONTROL and k in gap):
                    writer.write(connections[topic], k * DT_NS, raw)
        writer.set_custom_data("ship_sim.lost_messages", json.dumps({CONTROL: len(gap)}))
    run = read_bag(tmp_path / "bag")
    assert run.lost == {CONTROL: 17}
    assert metrics(run)["lost_in_recording"] == {CONTROL: 17}
    assert read_bag(bags[0]).lost == {}  # a bag without the key: none lost
