"""The topics of a run, by the node that publishes them, with their message types.

Names are relative to the ship's namespace unless they start with '/'.
"""

from __future__ import annotations

PUBLISHED_BY = {
    "plant": {
        "odom": "nav_msgs/msg/Odometry",
        "/clock": "rosgraph_msgs/msg/Clock",
        "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
        # the wrenches it accepted, once a simulated second (ship_graph.topics.ACCEPTED_WRENCHES_TOPIC)
        "plant/accepted_wrenches": "std_msgs/msg/Float64MultiArray",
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
    # ship_sensors.sensor_node: the measurements, and each step's delivered counts
    "sensors": {
        "sensors/gnss/fix": "sensor_msgs/msg/NavSatFix",
        "sensors/gnss/vel": "geometry_msgs/msg/TwistWithCovarianceStamped",
        "sensors/imu/data": "sensor_msgs/msg/Imu",
        "sensors/heading": "sensor_msgs/msg/Imu",
        "sensors/delivered": "std_msgs/msg/UInt64MultiArray",
    },
    "estimator": {"odometry/filtered": "nav_msgs/msg/Odometry"},  # ship_sensors.estimator_node
}
# Each client's input to the plant (what the plant waits for every step); with real actuators
# the controller's are its command topics instead (actuator_topics).
# The sensors and the estimator feed the next node of the lockstep (sensors -> estimator -> controller).
INPUT_TOPICS = {
    "controller": "control/wrench",
    "disturbance": "disturbance/wrench",
    "sensors": "sensors/delivered",
    "estimator": "odometry/filtered",
}
# The topics of a run with real actuators (plant control_input 'actuators'), by publisher,
# besides each actuator channel's std_msgs/Float64 command (controller, actuator_topics).
ACTUATED_PUBLISHED_BY = {
    "plant": {
        "actuators/delivered": "sensor_msgs/msg/JointState",
        "actuators/wrench": "geometry_msgs/msg/WrenchStamped",
    },
    "controller": {"control/actuation": "std_msgs/msg/Float64MultiArray"},
}
COMMAND_TYPE = "std_msgs/msg/Float64"


def actuator_topics(actuator_file: str = "") -> dict[str, dict[str, str]]:
    """ACTUATED_PUBLISHED_BY with the command topics of the actuator set's channels."""
    from ship_plant.actuators import load_actuator_set  # only for actuated runs

    commands = {c.topic: COMMAND_TYPE for c in load_actuator_set(actuator_file).channels}
    return {
        "plant": dict(ACTUATED_PUBLISHED_BY["plant"]),
        "controller": ACTUATED_PUBLISHED_BY["controller"] | commands,
    }


# Only the plant may publish these: the recorder writes them only while it is their sole publisher.
PLANT_ONLY = frozenset({"odom", "/clock"})
TOPIC_TYPES = {topic: msgtype for topics in PUBLISHED_BY.values() for topic, msgtype in topics.items()}


def resolve(topic: str, namespace: str = "/ship") -> str:
    return topic if topic.startswith("/") else f"{namespace.rstrip('/')}/{topic}"
