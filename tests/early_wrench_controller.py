"""A stranger's controller that sends, each step, a wrench stamped for the next step first and
then the step's own: the plant refuses the first by its stamp and applies the second
(tests/test_analysis_applied.py).  ROS's default QoS, standard messages only.

    ship-sim run SCENARIO --node controller=tests/early_wrench_controller.py
"""

from __future__ import annotations

import rclpy
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node

EARLY_FORCE = 5.0e7  # N: within the plant's max_abs_wrench (1e8), refused only by its stamp
APPLIED_FORCE = 1.0e3  # N
DT_NS = 10_000_000  # the scenario's step


class EarlyController(Node):
    def __init__(self) -> None:
        super().__init__("controller")
        self.pub = self.create_publisher(WrenchStamped, "control/wrench", 10)
        self.create_subscription(Odometry, "odom", self.on_odom, 10)

    def wrench(self, stamp_ns: int, frame_id: str, force: float) -> WrenchStamped:
        out = WrenchStamped()
        out.header.stamp.sec, out.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        out.header.frame_id = frame_id
        out.wrench.force.x = force
        return out

    def on_odom(self, msg: Odometry) -> None:
        t = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        self.pub.publish(self.wrench(t + DT_NS, msg.child_frame_id, EARLY_FORCE))
        self.pub.publish(self.wrench(t, msg.child_frame_id, APPLIED_FORCE))


def main() -> None:
    rclpy.init()
    node = EarlyController()
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
