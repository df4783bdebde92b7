"""The sensor node: GNSS, IMU and compass measurements derived from the plant's odometry, in lockstep.

For every odometry (every plant step, read keep-all so none is missed) each enabled sensor
that measures at this step takes a measurement stamped t_k (header.stamp = the time of
measurement), queued until its delivery step (latency + jitter, in steps: ship_sensors.schedule);
then everything due is published, and last `sensors/delivered` (std_msgs/UInt64MultiArray:
[t_k ns, fixes, velocities, imu samples, headings, refused states] delivered so far,
cumulative, labelled in layout.dim[0].label): the estimator's signal that step k's
deliveries are all sent (DDS keeps no order across topics; the counts say what to wait for).

Topics (REP-103 frames: ENU world, FLU sensor frames at the body origin):
- sensors/gnss/fix  sensor_msgs/NavSatFix, WGS-84 about the datum, covariance ENU m^2 (diagonal, known)
- sensors/gnss/vel  geometry_msgs/TwistWithCovarianceStamped, ENU m/s (as nmea_navsat_driver's vel)
- sensors/imu/data  sensor_msgs/Imu: orientation of imu_link in ENU, rate and specific force in imu_link
- sensors/heading   sensor_msgs/Imu carrying only the orientation (yaw, REP-103), the rest marked absent (-1)
A non-finite odometry is refused in one log line (no measurement at that step), the run goes on.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import TwistWithCovarianceStamped
from rclpy.node import Node
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus
from std_msgs.msg import MultiArrayDimension, UInt64MultiArray

from ship_graph.cdr import OdometrySample
from ship_graph.lifecycle import run_node
from ship_graph.messages import NS_PER_S, ns_to_stamp
from ship_graph.odometry import OdometryAnswerer
from ship_graph.parameters import declare
from ship_graph.topics import ALL_READER_QOS, DEFAULT_NAMESPACE, WRITER_QOS

from .compass import DEFAULT_SIGMA
from .frames import NED_TO_ENU, quaternion_zyx
from .geodesy import Datum
from .gnss import PRESETS as GNSS_PRESETS
from .gnss import GnssGrade
from .imu import PRESETS as IMU_PRESETS
from .imu import ImuGrade
from .schedule import period_steps
from .suite import STREAMS, SensorSuite, Timing

FIX_TOPIC = "sensors/gnss/fix"
GNSS_VEL_TOPIC = "sensors/gnss/vel"
IMU_TOPIC = "sensors/imu/data"
HEADING_TOPIC = "sensors/heading"
DELIVERED_TOPIC = "sensors/delivered"
DELIVERED_LABELS = ("t_ns", *STREAMS, "refused")  # the counts of sensors/delivered, after t_ns
GNSS_FRAME_ID, IMU_FRAME_ID, COMPASS_FRAME_ID = "gnss_link", "imu_link", "compass_link"
STATUS = {
    "fix": NavSatStatus.STATUS_FIX,
    "sbas_fix": NavSatStatus.STATUS_SBAS_FIX,
    "gbas_fix": NavSatStatus.STATUS_GBAS_FIX,
}
# The default datum: the Chao Phraya at Bangkok (an arbitrary choice; any point away from the poles)
DATUM = (13.7563, 100.4932, 0.0)


def _diagonal(values) -> list[float]:
    a, b, c = (float(v) for v in values)
    return [a, 0.0, 0.0, 0.0, b, 0.0, 0.0, 0.0, c]


class SensorNode(Node):
    def __init__(self, **node_options) -> None:
        super().__init__("sensors", namespace=DEFAULT_NAMESPACE, **node_options)
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        self.dt = d("dt", 0.01, "the plant's step, s (the odometry's period: rates divide it)", 1e-4, 1.0)
        seed = d("seed", 1, "seed of every sensor's noise and jitter: same seed, same bag", 0, 2**31 - 1)
        self.min_subscribers = d(
            "min_subscribers",
            0,
            "wait for this many subscribers of sensors/delivered (the estimator) before the first answer",
            0,
            100,
        )
        self.datum = Datum(
            d("datum.latitude", DATUM[0], "WGS-84 latitude of the plant's NED origin, deg", -89.9, 89.9),
            d("datum.longitude", DATUM[1], "WGS-84 longitude of the NED origin, deg", -180.0, 180.0),
            d("datum.height", DATUM[2], "ellipsoidal height of the NED origin, m", -1e4, 1e5),
        )
        self.suite = SensorSuite(
            self.dt, seed, self._declare_gnss(d), self._declare_imu(d), self._declare_compass(d)
        )
        self.counts = dict.fromkeys(STREAMS, 0)
        self.refused = 0
        self.fix_pub = self.create_publisher(NavSatFix, FIX_TOPIC, WRITER_QOS)
        self.vel_pub = self.create_publisher(TwistWithCovarianceStamped, GNSS_VEL_TOPIC, WRITER_QOS)
        self.imu_pub = self.create_publisher(Imu, IMU_TOPIC, WRITER_QOS)
        self.heading_pub = self.create_publisher(Imu, HEADING_TOPIC, WRITER_QOS)
        self.delivered_pub = self.create_publisher(UInt64MultiArray, DELIVERED_TOPIC, WRITER_QOS)
        self.delivered = UInt64MultiArray()
        n = len(DELIVERED_LABELS)
        self.delivered.layout.dim = [MultiArrayDimension(label=",".join(DELIVERED_LABELS), size=n, stride=n)]
        self.streams = {
            "fix": (self.fix_pub, self._fix),
            "vel": (self.vel_pub, self._velocity),
            "imu": (self.imu_pub, self._imu),
            "heading": (self.heading_pub, self._heading),
        }
        self.odometry = OdometryAnswerer(
            self,
            self.on_odom,
            self.delivered_pub,
            qos=ALL_READER_QOS,
            finite_only=False,
            also_ready=self._outputs_matched,
            observer=True,  # the measurements are the run's record: the last ones too
        )
        self.get_logger().info(
            "sensors: "
            + (
                "; ".join(
                    f"{k} every {s.period} steps, latency {s.latency} + jitter <= {s.jitter} steps"
                    for k, s in self.suite.schedules.items()
                )
                or "none"
            )
        )

    # --- parameters -----------------------------------------------------------------------
    def _timing(self, d, name: str, rate: float) -> Timing:
        hz = d(f"{name}.rate", rate, f"{name} measurements per second, Hz", 0.001, 10000.0)
        return Timing(
            period_steps(hz, self.dt, f"{name}.rate"),
            d(f"{name}.latency", 0, f"{name}: plant steps from measurement to delivery", 0, 100000),
            d(f"{name}.jitter", 0, f"{name}: up to this many more steps, uniform, deterministic", 0, 100000),
        )

    def _declare_gnss(self, d):
        enabled = d("gnss.enabled", True, "GNSS receiver on")
        preset = d(
            "gnss.preset", "rtk", "receiver grade: its default sigmas and bias", choices=tuple(GNSS_PRESETS)
        )
        p = GNSS_PRESETS[preset]
        grade = GnssGrade(
            d(
                "gnss.horizontal_sigma",
                p.horizontal_sigma,
                "1 sigma per horizontal axis (white + bias), m",
                0.0,
                1e3,
            ),
            d("gnss.vertical_sigma", p.vertical_sigma, "1 sigma vertical (white + bias), m", 0.0, 1e3),
            d("gnss.velocity_sigma", p.velocity_sigma, "1 sigma per axis of the velocity, m/s", 0.0, 1e3),
            d(
                "gnss.bias_fraction",
                p.bias_fraction,
                "share of the position variance in the drifting bias",
                0.0,
                1.0,
            ),
            d(
                "gnss.bias_tau",
                p.bias_tau,
                "correlation time of the bias (first-order Gauss-Markov), s",
                1e-3,
                1e7,
            ),
            p.status,
        )
        timing = self._timing(d, "gnss", 5.0)
        return (grade, timing) if enabled else None

    def _declare_imu(self, d):
        enabled = d("imu.enabled", True, "IMU on")
        preset = d("imu.preset", "vrx", "IMU grade: its default sigmas", choices=tuple(IMU_PRESETS))
        p = IMU_PRESETS[preset]
        grade = ImuGrade(
            d("imu.gyro_sigma", p.gyro_sigma, "gyro white noise per sample, rad/s", 0.0, 10.0),
            d("imu.accel_sigma", p.accel_sigma, "accelerometer white noise per sample, m/s^2", 0.0, 100.0),
            d(
                "imu.gyro_bias_sigma",
                p.gyro_bias_sigma,
                "gyro bias instability (Gauss-Markov sigma), rad/s",
                0.0,
                10.0,
            ),
            d("imu.gyro_bias_tau", p.gyro_bias_tau, "gyro bias correlation time, s", 1e-3, 1e7),
            d(
                "imu.accel_bias_sigma",
                p.accel_bias_sigma,
                "accelerometer bias instability, m/s^2",
                0.0,
                100.0,
            ),
            d("imu.accel_bias_tau", p.accel_bias_tau, "accelerometer bias correlation time, s", 1e-3, 1e7),
            d(
                "imu.roll_pitch_sigma",
                p.roll_pitch_sigma,
                "orientation output noise, roll and pitch, rad",
                0.0,
                1.0,
            ),
            d("imu.yaw_sigma", p.yaw_sigma, "orientation output noise, yaw, rad", 0.0, 3.0),
        )
        timing = self._timing(d, "imu", 100.0)
        return (grade, timing) if enabled else None

    def _declare_compass(self, d):
        enabled = d("compass.enabled", True, "heading sensor on")
        sigma = d(
            "compass.sigma",
            DEFAULT_SIGMA,
            "heading white noise, rad (0.5 deg: a satellite compass)",
            0.0,
            3.0,
        )
        timing = self._timing(d, "compass", 10.0)
        return (sigma, timing) if enabled else None

    def _outputs_matched(self) -> bool:
        """Every output matched with every subscriber the graph lists, and the estimator on delivered."""
        for pub, _ in self.streams.values():
            if pub.get_subscription_count() < len(self.get_subscriptions_info_by_topic(pub.topic_name)):
                return False
        return self.delivered_pub.get_subscription_count() >= self.min_subscribers

    # --- each step ------------------------------------------------------------------------
    def on_odom(self, sample: OdometrySample) -> None:
        t_ns = sample.stamp_ns
        k = round(t_ns / (self.dt * NS_PER_S))
        x = sample.state
        if not np.all(np.isfinite(x)):
            self.refused += 1
            self.get_logger().error(
                f"state at t = {t_ns / NS_PER_S:.3f} s is not finite: refused, no measurement"
            )
            x = None
        for stream, taken, value in self.suite.step(k, x):
            pub, build = self.streams[stream]
            pub.publish(build(ns_to_stamp(round(taken * self.dt * NS_PER_S)), value))
            self.counts[stream] += 1
        self.delivered.data = [t_ns, *(self.counts[s] for s in STREAMS), self.refused]
        self.delivered_pub.publish(self.delivered)

    # --- messages -------------------------------------------------------------------------
    def _fix(self, stamp, position_ned: np.ndarray) -> NavSatFix:
        msg = NavSatFix()
        msg.header.stamp, msg.header.frame_id = stamp, GNSS_FRAME_ID
        msg.status.status = STATUS[self.suite.gnss.grade.status]
        msg.status.service = NavSatStatus.SERVICE_GPS
        msg.latitude, msg.longitude, msg.altitude = self.datum.to_geodetic(position_ned)
        msg.position_covariance = _diagonal(NED_TO_ENU @ self.suite.gnss.position_variance)
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
        return msg

    def _velocity(self, stamp, velocity_ned: np.ndarray) -> TwistWithCovarianceStamped:
        msg = TwistWithCovarianceStamped()
        msg.header.stamp, msg.header.frame_id = stamp, GNSS_FRAME_ID
        v = NED_TO_ENU @ velocity_ned
        msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.linear.z = (float(c) for c in v)
        cov = np.zeros((6, 6))
        cov[:3, :3] = np.diag(NED_TO_ENU @ self.suite.gnss.velocity_variance)
        cov[3:, 3:] = np.diag([-1.0, 0.0, 0.0])  # no angular velocity from a receiver
        msg.twist.covariance = cov.ravel().tolist()
        return msg

    def _imu(self, stamp, sample) -> Imu:
        q, rate, force = sample
        msg = Imu()
        msg.header.stamp, msg.header.frame_id = stamp, IMU_FRAME_ID
        o = msg.orientation
        o.w, o.x, o.y, o.z = (float(c) for c in q)
        msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = (float(c) for c in rate)
        a = msg.linear_acceleration
        a.x, a.y, a.z = (float(c) for c in force)
        g = self.suite.imu.grade
        msg.orientation_covariance = _diagonal(self.suite.imu.orientation_sigma**2)
        msg.angular_velocity_covariance = _diagonal([g.gyro_sigma**2 + g.gyro_bias_sigma**2] * 3)
        msg.linear_acceleration_covariance = _diagonal([g.accel_sigma**2 + g.accel_bias_sigma**2] * 3)
        return msg

    def _heading(self, stamp, yaw_enu: float) -> Imu:
        msg = Imu()
        msg.header.stamp, msg.header.frame_id = stamp, COMPASS_FRAME_ID
        o = msg.orientation
        o.w, o.x, o.y, o.z = (float(c) for c in quaternion_zyx(0.0, 0.0, yaw_enu))
        big = 1e6  # roll and pitch not measured: huge variance, as robot_localization reads it
        msg.orientation_covariance = _diagonal([big, big, self.suite.compass.sigma**2])
        msg.angular_velocity_covariance[0] = -1.0  # absent (sensor_msgs/Imu)
        msg.linear_acceleration_covariance[0] = -1.0
        return msg


def main() -> None:
    run_node(SensorNode, "sensors")  # drains what it lags by (bounded by what is there, at most 10 s)


if __name__ == "__main__":
    main()
