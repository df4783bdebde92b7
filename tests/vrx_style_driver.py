"""A stranger's VRX-style driver for `--node controller=...`: a plain rclpy node, ROS's
default QoS, one std_msgs/Float64 per actuator topic answering each odometry (8 kN on each
propeller, 0.05 rad of rudder, nothing else).  It publishes none of the project's analysis."""

import rclpy
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import Float64

TOPICS = {
    "thrusters/port/thrust": 8000.0,
    "thrusters/starboard/thrust": 8000.0,
    "thrusters/bow/thrust": 0.0,
    "thrusters/port/pos": 0.05,
    "thrusters/starboard/pos": 0.05,
    "thrusters/fin_port/pos": 0.0,
    "thrusters/fin_starboard/pos": 0.0,
}


class Driver(Node):
    def __init__(self):
        super().__init__("vrx_driver")
        self.pubs = {t: self.create_publisher(Float64, t, 10) for t in TOPICS}
        self.create_subscription(Odometry, "odom", self.on_odom, 10)

    def on_odom(self, msg):
        for t, v in TOPICS.items():
            self.pubs[t].publish(Float64(data=v))


def main():
    rclpy.init()
    node = Driver()
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


if __name__ == "__main__":
    main()
