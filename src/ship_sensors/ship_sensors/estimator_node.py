"""The estimator node: odometry/filtered (nav_msgs/Odometry with covariance) from the sensors, in lockstep.

Reads sensors/gnss/fix, sensors/gnss/vel, sensors/imu/data, sensors/heading and
sensors/delivered (all keep-all).  A delivered message of step k says how many messages of
each stream the sensor node has sent by then; once those have arrived, each goes into the
filter at its stamp (ship_sensors.estimator.DelayedFusion: late ones replayed into the
history) and, at every publish_period, the estimate predicted to t_k is published stamped t_k:
the controller answers it as it would the plant's odometry (state_topic odometry/filtered).

Frames (REP-105, as robot_localization publishes): pose in `odom` (ENU, the origin and axes
of `world`: the datum), twist in `base_link` (FLU); covariances as the filter has them.
The filter models the sensors by their presets (gnss.preset, imu.preset, compass.sigma):
give it the sensor node's.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from geometry_msgs.msg import TwistWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import Imu, NavSatFix
from std_msgs.msg import UInt64MultiArray

from ship_graph.lifecycle import run_node
from ship_graph.messages import NS_PER_S, ns_to_stamp, stamp_to_ns
from ship_graph.parameters import declare
from ship_graph.topics import (
    ALL_READER_QOS,
    DEFAULT_NAMESPACE,
    ESTIMATE_BODY_FRAME_ID,
    ESTIMATE_WORLD_FRAME_ID,
    FILTERED_ODOM_TOPIC,
    WRITER_QOS,
)

from .compass import DEFAULT_SIGMA
from .ekf_kernel import warm_up
from .estimator import (
    DelayedFusion,
    Ekf,
    heading_event,
    imu_event,
    initial_position_error,
    initial_state,
    noise_model,
    odometry_state,
)
from .frames import FRD_TO_FLU, NED_TO_ENU, q_enu_flu, rotation
from .geodesy import Datum
from .gnss import PRESETS as GNSS_PRESETS
from .imu import PRESETS as IMU_PRESETS
from .suite import STREAMS

TOPICS = {
    "fix": ("sensors/gnss/fix", NavSatFix),
    "vel": ("sensors/gnss/vel", TwistWithCovarianceStamped),
    "imu": ("sensors/imu/data", Imu),
    "heading": ("sensors/heading", Imu),
}
DELIVERED_TOPIC = "sensors/delivered"
DATUM = (13.7563, 100.4932, 0.0)  # the sensor node's default
POSE_TO_REP103 = np.zeros((6, 6))
POSE_TO_REP103[:3, :3] = NED_TO_ENU
POSE_TO_REP103[3:, 3:] = np.diag([1.0, -1.0, -1.0])  # roll, pitch, yaw of FLU in ENU against FRD in NED
TWIST_TO_FLU = np.kron(np.eye(2), FRD_TO_FLU)


class EstimatorNode(Node):
    def __init__(self, **node_options) -> None:
        super().__init__("estimator", namespace=DEFAULT_NAMESPACE, **node_options)
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        self.dt = d("dt", 0.01, "the plant's step, s", 1e-4, 1.0)
        period = d(
            "publish_period",
            0.0,
            "s between estimates (a multiple of dt; the controller's control_period); 0: dt",
            0.0,
            100.0,
        )
        self.publish_every = 1 if period == 0 else round(period / self.dt)
        if period and abs(self.publish_every * self.dt - period) > 1e-9 * period:
            raise ValueError(
                f"parameter 'publish_period': {period} s is not a whole number of dt = {self.dt} s"
            )
        self.min_subscribers = d(
            "min_subscribers",
            0,
            "wait for this many subscribers of odometry/filtered (the controller)",
            0,
            100,
        )
        self.datum = Datum(
            d("datum.latitude", DATUM[0], "the sensor node's datum latitude, deg", -89.9, 89.9),
            d("datum.longitude", DATUM[1], "the sensor node's datum longitude, deg", -180.0, 180.0),
            d("datum.height", DATUM[2], "the sensor node's datum height, m", -1e4, 1e5),
        )
        gnss = GNSS_PRESETS[
            d("gnss.preset", "rtk", "the receiver's grade the filter assumes", choices=tuple(GNSS_PRESETS))
        ]
        imu = IMU_PRESETS[
            d("imu.preset", "vrx", "the IMU's grade the filter assumes", choices=tuple(IMU_PRESETS))
        ]
        compass = d("compass.sigma", DEFAULT_SIGMA, "the compass's noise the filter assumes, rad", 1e-6, 3.0)
        imu_period = 1.0 / d("imu.rate", 100.0, "the IMU's rate, Hz (for the process noise)", 0.001, 10000.0)
        self.noise = noise_model(gnss, imu, compass, imu_period)
        warm_up()  # the filter's kernels, at start rather than at the first step
        pose = np.array(
            d(
                "initial_pose",
                [0.0] * 6,
                "[x y z m, phi theta psi rad] NED: where the run starts (a known berth)",
            )
        )
        velocity = np.array(d("initial_velocity", [0.0] * 6, "[u v w, p q r] body: the start's velocity"))
        if pose.size != 6 or velocity.size != 6 or not np.all(np.isfinite(np.concatenate([pose, velocity]))):
            raise ValueError("parameter 'initial_pose' / 'initial_velocity': 6 finite numbers each")
        sigmas = (
            d("initial_sigma.position", 1.0, "1 sigma of initial_pose's position, m", 1e-6, 1e6),
            d("initial_sigma.velocity", 0.5, "1 sigma of initial_velocity, m/s", 1e-6, 1e3),
            d("initial_sigma.angle", 0.1, "1 sigma of initial_pose's angles, rad", 1e-6, 10.0),
        )
        error = d(
            "initial_error.position",
            0.0,
            "1 sigma, m, per horizontal axis, of an error added to initial_pose's north and east, "
            "drawn from seed: an unknown start (0: the filter starts at initial_pose)",
            0.0,
            1e6,
        )
        seed = d("seed", 1, "seed of initial_error's draw: same seed, same start", 0, 2**31 - 1)
        pose = pose + np.concatenate([initial_position_error(seed, error), np.zeros(3)])
        window = d(
            "history",
            5.0,
            "s of events kept for late measurements (at least the largest latency)",
            0.01,
            600.0,
        )
        from .frames import quaternion_zyx

        v_ned = rotation(quaternion_zyx(*pose[3:])) @ velocity[:3]
        self.fusion = DelayedFusion(
            Ekf(self.noise), initial_state(pose, v_ned, sigmas, self.noise), round(window * NS_PER_S)
        )
        self.world_frame_id = d("world_frame_id", ESTIMATE_WORLD_FRAME_ID, "frame of the pose (ENU, REP-105)")
        self.base_frame_id = d("base_frame_id", ESTIMATE_BODY_FRAME_ID, "frame of the twist (FLU)")
        self.buffers = {s: deque() for s in STREAMS}
        self.taken = dict.fromkeys(STREAMS, 0)
        self.syncs: deque = deque()
        for stream, (topic, kind) in TOPICS.items():
            self.create_subscription(kind, topic, lambda m, s=stream: self._on_message(s, m), ALL_READER_QOS)
        self.create_subscription(UInt64MultiArray, DELIVERED_TOPIC, self._on_delivered, ALL_READER_QOS)
        self.pub = self.create_publisher(Odometry, FILTERED_ODOM_TOPIC, WRITER_QOS)
        self.ready = False
        self._timer = self.create_timer(0.005, self._drain)
        self.odom = Odometry()
        self.odom.header.frame_id, self.odom.child_frame_id = self.world_frame_id, self.base_frame_id

    def _on_message(self, stream: str, msg) -> None:
        self.buffers[stream].append(msg)
        self._drain()

    def _on_delivered(self, msg: UInt64MultiArray) -> None:
        self.syncs.append(list(msg.data))
        self._drain()

    def _matched(self) -> bool:
        if self.ready:
            return True
        listed = len(self.get_subscriptions_info_by_topic(self.pub.topic_name))
        count = self.pub.get_subscription_count()
        self.ready = count >= listed and count >= self.min_subscribers
        if self.ready:
            self._timer.cancel()
        return self.ready

    def _drain(self) -> None:
        while self.syncs and self._matched():
            t_ns, *counts = self.syncs[0]
            wanted = dict(zip(STREAMS, counts[: len(STREAMS)], strict=True))
            if any(len(self.buffers[s]) + self.taken[s] < wanted[s] for s in STREAMS):
                return  # a delivery of this step is still on its way
            self.syncs.popleft()
            for stream in STREAMS:
                while self.taken[stream] < wanted[stream]:
                    self._fuse(stream, self.buffers[stream].popleft())
                    self.taken[stream] += 1
            k = round(t_ns / (self.dt * NS_PER_S))
            if k % self.publish_every == 0:
                self._publish(t_ns)

    def _fuse(self, stream: str, msg) -> None:
        t_ns = stamp_to_ns(msg.header.stamp)
        if stream == "fix":
            self.fusion.add("fix", t_ns, self.datum.to_ned(msg.latitude, msg.longitude, msg.altitude))
        elif stream == "vel":
            v = msg.twist.twist.linear
            self.fusion.add("vel", t_ns, NED_TO_ENU @ np.array([v.x, v.y, v.z]))
        elif stream == "imu":
            o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
            self.fusion.add(
                "imu",
                t_ns,
                imu_event(
                    np.array([o.w, o.x, o.y, o.z]), np.array([w.x, w.y, w.z]), np.array([a.x, a.y, a.z])
                ),
            )
        else:
            o = msg.orientation
            yaw = 2.0 * np.arctan2(o.z, o.w)  # a yaw-only quaternion
            self.fusion.add("heading", t_ns, heading_event(float(yaw)))

    def _publish(self, t_ns: int) -> None:
        state, pose_cov, twist_cov = odometry_state(self.fusion.estimate(t_ns), self.noise)
        msg = self.odom
        msg.header.stamp = ns_to_stamp(t_ns)
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        p.x, p.y, p.z = (float(c) for c in NED_TO_ENU @ state[:3])
        q.w, q.x, q.y, q.z = (float(c) for c in q_enu_flu(state[3:7]))
        v, w = msg.twist.twist.linear, msg.twist.twist.angular
        v.x, v.y, v.z = (float(c) for c in FRD_TO_FLU @ state[7:10])
        w.x, w.y, w.z = (float(c) for c in FRD_TO_FLU @ state[10:13])
        msg.pose.covariance = (POSE_TO_REP103 @ pose_cov @ POSE_TO_REP103.T).ravel().tolist()
        msg.twist.covariance = (TWIST_TO_FLU @ twist_cov @ TWIST_TO_FLU.T).ravel().tolist()
        self.pub.publish(msg)


def main() -> None:
    run_node(EstimatorNode, "estimator")  # drains the sensors' last messages (at most 10 s)


if __name__ == "__main__":
    main()
