"""The graph's contract on the wire: topic names, frames, the QoS profiles, the sole-publisher rule.

Topic names are relative, so the node namespace (default /ship, change it with
`--ros-args -r __ns:=/other`) puts a second ship in the same graph.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

DEFAULT_NAMESPACE = "/ship"
ODOM_TOPIC = "odom"
CONTROL_WRENCH_TOPIC = "control/wrench"
DISTURBANCE_WRENCH_TOPIC = "disturbance/wrench"
WORLD_FRAME_ID = "world_ned"  # REP-103 suffix: x north, y east, z down
BODY_FRAME_ID = "base_link_frd"  # x forward, y starboard, z down
# The estimator's output (robot_localization's name, REP-105's frames): pose in ENU `odom`
# (origin and axes those of `world`, the ENU twin of world_ned), twist in FLU `base_link`.
FILTERED_ODOM_TOPIC = "odometry/filtered"
STATE_TOPICS = (ODOM_TOPIC, FILTERED_ODOM_TOPIC)  # what a controller may read (its state_topic)
ESTIMATE_WORLD_FRAME_ID = "odom"  # x east, y north, z up
ESTIMATE_BODY_FRAME_ID = "base_link"  # x forward, y left, z up
# The wrenches the plant accepted in lockstep (the first valid one of each step and input), a
# std_msgs/Float64MultiArray once a diagnostics period and at the end: one row per wrench,
# ACCEPTED_WRENCH_LABELS (input: the index in ACCEPTED_INPUTS), layout.dim[0] labelled with
# them (rows), dim[1] the columns.  What the analysis takes as applied: the clients' own
# messages cannot show which one the plant refused by its stamp.
ACCEPTED_WRENCHES_TOPIC = "plant/accepted_wrenches"
ACCEPTED_INPUTS = ("control", "disturbance")
ACCEPTED_WRENCH_LABELS = ("stamp_s", "input", "fx", "fy", "fz", "mx", "my", "mz")
# A bag's metadata.yaml custom_data key: JSON {topic: messages DDS reported lost before they
# reached the recorder} (written by the recorder, read by the analysis); absent: none lost.
LOST_MESSAGES_KEY = "ship_sim.lost_messages"

# QoS contract of the graph (docs/graph.md, "QoS contract").  All reliable.
#
# Writers keep a deep history and offer it to late readers (transient local).  A
# transient-local writer matches readers of either durability, so any ROS 2 client
# (default QoS: reliable, volatile, keep-last 10) hears the graph, and a recorder that
# asks for transient local gets what was published before it matched.
WRITER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10_000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# Readers are volatile: a reader that asks for transient local refuses every volatile
# writer (DDS's request-offered rule), which is the default of rclpy, rclcpp and `ros2
# topic pub`.  Nothing is lost by it in lockstep: the plant publishes step 0 only once
# every client's odometry reader and wrench writer are matched (`wait_for_graph`), and
# the project's clients answer only once their wrench writer is matched with the plant.
# The plant's inputs read keep-all: every wrench is seen, none dropped by a burst.
ALL_READER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
# Readers that answer the newest state only: the clients' odom.  In lockstep one odom is
# outstanding at a time.
LATEST_READER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def sole_publisher(subscription) -> bool:
    """True while exactly one publisher is matched with subscription.

    The plant is the only source of odometry and /clock in a run.  rclpy 7.1's message
    info carries no publisher GID (measured: source and received timestamps and sequence
    numbers only), so a message cannot be traced to its writer; what can be seen is how
    many writers are matched.  DDS delivers a writer's data only after matching it, so
    a second writer's message never arrives while this says True.
    """
    return subscription.get_publisher_count() == 1


def publishers_on_graph(node, resolved_topic: str) -> int:
    """node.count_publishers of a resolved (fully qualified) topic name, as the lockstep asks it
    at every step: rclpy's expands and validates the name at each call (12 us; this 2 us)."""
    with node.handle:
        return node.handle.get_count_publishers(resolved_topic)
