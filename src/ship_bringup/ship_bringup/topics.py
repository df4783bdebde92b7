"""The topics of a run, by the node that publishes them, with their message types.

Names are relative to the ship's namespace unless they start with '/'.
"""

from __future__ import annotations

PUBLISHED_BY = {
    "plant": {
        "odom": "nav_msgs/msg/Odometry",
        "/clock": "rosgraph_msgs/msg/Clock",
        "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    },
    "controller": {
        "control/wrench": "geometry_msgs/msg/WrenchStamped",
        # Q^c, Q^u and the constraint errors in one message per step (controller_node)
        "control/analysis": "std_msgs/msg/Float64MultiArray",
    },
    "disturbance": {
        "disturbance/wrench": "geometry_msgs/msg/WrenchStamped",
        # the wind and wave wrenches in one message per step (disturbance_node)
        "disturbance/analysis": "std_msgs/msg/Float64MultiArray",
    },
}
# Only the plant may publish these: the recorder writes them only while it is their sole publisher.
PLANT_ONLY = frozenset({"odom", "/clock"})
TOPIC_TYPES = {topic: msgtype for topics in PUBLISHED_BY.values() for topic, msgtype in topics.items()}


def resolve(topic: str, namespace: str = "/ship") -> str:
    return topic if topic.startswith("/") else f"{namespace.rstrip('/')}/{topic}"
