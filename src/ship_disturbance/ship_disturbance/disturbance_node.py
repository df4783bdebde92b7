"""The disturbance node: answers each /ship/odom with the wind + wave wrench on /ship/disturbance/wrench.

Stamped with the odometry stamp it answers, so it serves the plant's lockstep.  The parts
are published too, for analysis, in one message per step on disturbance/analysis
(std_msgs/Float64MultiArray: [stamp_s, wind_fx .. wind_mz, wave_fx .. wave_mz], body frame,
the labels comma-separated in layout.dim[0].label, as the controller's control/analysis).
The current is a plant parameter (it acts through the plant's damping), not a load of this node.
"""

from __future__ import annotations

from dataclasses import replace

from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from ship_graph.cdr import Float64ArrayEncoder, OdometrySample, WrenchEncoder
from ship_graph.lifecycle import run_node
from ship_graph.messages import NS_PER_S
from ship_graph.odometry import OdometryAnswerer
from ship_graph.parameters import declare, on_set_parameters
from ship_graph.topics import BODY_FRAME_ID, DEFAULT_NAMESPACE, DISTURBANCE_WRENCH_TOPIC, WRITER_QOS
from ship_plant.vessel import load_vessel

from .loads import WAVE_MODES, EnvironmentConditions, EnvironmentLoads

ANALYSIS_TOPIC = "disturbance/analysis"
WRENCH_LABELS = ("fx", "fy", "fz", "mx", "my", "mz")  # a wrench part's labels: {part}_fx, ...
WRENCH_PARTS = ("wind", "wave")  # the parts in disturbance/analysis, after stamp_s
ANALYSIS_LABELS = ("stamp_s", *(f"{part}_{c}" for part in WRENCH_PARTS for c in WRENCH_LABELS))
# Parameters that can change while running -> the EnvironmentConditions field they set.
DYNAMIC_WIND = {
    "wind.enabled": "wind_enabled",
    "wind.speed": "wind_speed",
    "wind.direction": "wind_direction",
}


class DisturbanceNode(Node):
    def __init__(self, **node_options) -> None:
        super().__init__("disturbance", namespace=DEFAULT_NAMESPACE, **node_options)
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        defaults = EnvironmentConditions()
        vessel = load_vessel(d("vessel_file", "", "vessel parameter file; empty: the packaged catamaran"))
        self.body_frame_id = d("body_frame_id", BODY_FRAME_ID, "frame id of the published wrenches (FRD)")
        conditions = EnvironmentConditions(
            wind_enabled=d("wind.enabled", defaults.wind_enabled, "apply wind loads", dynamic=True),
            wind_speed=d("wind.speed", defaults.wind_speed, "mean wind speed, m/s", 0.0, 80.0, dynamic=True),
            wind_direction=d(
                "wind.direction",
                defaults.wind_direction,
                "wind comes FROM, deg (0 N, 90 E)",
                -360.0,
                360.0,
                dynamic=True,
            ),
            gust_std=d(
                "wind.gust_std", defaults.gust_std, "gust speed standard deviation, m/s; 0: none", 0.0, 40.0
            ),
            gust_correlation_time=d(
                "wind.gust_correlation_time",
                defaults.gust_correlation_time,
                "gust correlation time, s",
                0.01,
                3600.0,
            ),
            wave_mode=d("waves.mode", defaults.wave_mode, "none, regular or jonswap", choices=WAVE_MODES),
            wave_height=d("waves.height", defaults.wave_height, "H (regular) or Hs (jonswap), m", 0.0, 20.0),
            wave_period=d("waves.period", defaults.wave_period, "T (regular) or Tp (jonswap), s", 0.5, 30.0),
            wave_gamma=d("waves.gamma", defaults.wave_gamma, "JONSWAP peak enhancement factor", 1.0, 10.0),
            wave_direction=d(
                "waves.direction",
                defaults.wave_direction,
                "waves travel TOWARDS, deg (0 N, 90 E)",
                -360.0,
                360.0,
            ),
            wave_components=d("waves.components", defaults.wave_components, "JONSWAP components", 1, 5000),
            water_depth=d("waves.water_depth", defaults.water_depth, "water depth, m", 0.1, 1e4),
            seed=d("seed", defaults.seed, "seed of wave phases and gusts: same seed, same run", 0, 2**31 - 1),
        )
        self.loads = EnvironmentLoads(vessel, conditions)
        self.pub = self.create_publisher(WrenchStamped, DISTURBANCE_WRENCH_TOPIC, WRITER_QOS)
        self.analysis_pub = self.create_publisher(Float64MultiArray, ANALYSIS_TOPIC, WRITER_QOS)
        analysis = Float64MultiArray()
        n = len(ANALYSIS_LABELS)
        analysis.layout.dim = [MultiArrayDimension(label=",".join(ANALYSIS_LABELS), size=n, stride=n)]
        self.analysis = Float64ArrayEncoder(analysis)
        self.wrench = WrenchEncoder(self.body_frame_id)
        self.odometry = OdometryAnswerer(self, self.on_odom, self.pub)
        on_set_parameters(self, self._set_wind)
        self.get_logger().info(f"environment: {conditions}")

    def _set_wind(self, values: dict[str, object]) -> str | None:
        """wind.enabled, wind.speed, wind.direction take effect from the next step."""
        changes = {DYNAMIC_WIND[name]: value for name, value in values.items() if name in DYNAMIC_WIND}
        self.loads.conditions = replace(self.loads.conditions, **changes)
        return None

    def on_odom(self, sample: OdometrySample) -> None:
        t = sample.stamp_ns / NS_PER_S
        wind, wave = self.loads.wrench(sample.state, t)
        self.pub.publish(self.wrench.encode(sample.stamp_ns, wind + wave))  # first: the plant waits on it
        # the parts while the plant integrates (off the lockstep's path)
        self.analysis_pub.publish(self.analysis.encode([t, *wind.tolist(), *wave.tolist()]))


def main() -> None:
    run_node(DisturbanceNode, "disturbance", drain_limit_s=1.0)


if __name__ == "__main__":
    main()
