"""The baseline controller node: the controller's interface, a marine engineer's control law.

Answers each /ship/odom with the wrench of one baseline law on /ship/control/wrench (stamped
with the odometry's stamp, through ship_graph.odometry.OdometryAnswerer), exactly as
controller_node does, so a scenario swaps one for the other and nothing else changes:

- `baseline.law`: los_pid (pid_autopilot), los_ismc (sliding_mode), backstepping
  (backstepping, a stand-in for the paper's ref. [37]) or dp_pid (dp_pid, station keeping);
- the path from the same `path.*` parameters as controller_node (ship_controller.path), and
  each law's gains from its `from_vessel` rule on the nominal model of `vessel_file`.

The runner starts this node as the scenario's `controller` when its controller section has a
`baseline` group (ship_bringup.processes.node_module).  On /diagnostics (hardware_id
ship_controller, as controller_node: the analysis reads the path from it) it names the law
and the path group; on control/analysis it publishes [stamp_s, fx .. mz of the law's wrench]
per step (labels baseline_fx ..), for the analysis.

Through real actuators (the plant's `control_input: actuators`): `actuation.mode generalised`
allocates the law's wrench to the actuator set's channels as controller_node's mode generalised
does (ship_controller.actuation.Actuation: what the channels can reach in a step, weighted by the
nominal M^-1), publishes one std_msgs/Float64 per channel, the demand on control/wrench (for the
analysis), and control/actuation [stamp_s, commands, residual per wrench row, saturated force
variables] as controller_node does.
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension

from ship_graph.cdr import Float64ArrayEncoder, OdometrySample, WrenchEncoder
from ship_graph.lifecycle import run_node
from ship_graph.messages import NS_PER_S, ns_to_stamp
from ship_graph.odometry import OdometryAnswerer, declare_state_input
from ship_graph.parameters import declare
from ship_graph.topics import BODY_FRAME_ID, CONTROL_WRENCH_TOPIC, DEFAULT_NAMESPACE, WRITER_QOS
from ship_plant.vessel import load_vessel

from .baseline_laws import BASELINE_LAWS, build_law
from .path import declare_path

ANALYSIS_TOPIC = "control/analysis"
ACTUATION_TOPIC = "control/actuation"  # as controller_node's
DIAGNOSTICS_TOPIC = "/diagnostics"
DIAGNOSTICS_HARDWARE_ID = "ship_controller"  # as controller_node: the analysis reads the path from it
ANALYSIS_LABELS = (
    "stamp_s",
    "baseline_fx",
    "baseline_fy",
    "baseline_fz",
    "baseline_mx",
    "baseline_my",
    "baseline_mz",
)


class BaselineControllerNode(Node):
    def __init__(self, **node_options) -> None:
        super().__init__("controller", namespace=DEFAULT_NAMESPACE, **node_options)
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        vessel_file = d("vessel_file", "", "vessel parameter file of the nominal model; empty: the catamaran")
        self.body_frame_id = d("body_frame_id", BODY_FRAME_ID, "frame id of the published wrenches (FRD)")
        self.law_name = d("baseline.law", "los_pid", "the baseline control law", choices=BASELINE_LAWS)
        settings = {
            "roll_alpha": d(
                "baseline.roll_alpha", 4.0, "roll PD at the roll constraint's alpha, 1/s^2", 1e-6, 1e6
            ),
            "roll_beta": d("baseline.roll_beta", 4.0, "roll PD at the roll constraint's beta, 1/s", 0.0, 1e6),
            "separation": d(
                "baseline.guidance_separation", 2.0, "LOS loop bandwidth = path omega_n / this", 1.0, 100.0
            ),
            "max_turn_rate": d(
                "baseline.ismc.max_turn_rate",
                0.1,
                "los_ismc: r_max of the switching gain's bound, rad/s",
                1e-6,
                10.0,
            ),
            "setpoint": d("baseline.dp.setpoint", [0.0, 0.0, 0.0], "dp_pid: [x, y, psi] to hold (m, m, rad)"),
            "dp_alpha": d(
                "baseline.dp.alpha", 1.0, "dp_pid: omega_n^2 of the position loops, 1/s^2", 1e-6, 1e6
            ),
            "dp_beta": d("baseline.dp.beta", 2.0, "dp_pid: 2 zeta omega_n, 1/s", 0.0, 1e6),
        }
        self.path = declare_path(d)
        self.diagnostics_period_ns = round(
            d("diagnostics_period", 1.0, "simulated s between /diagnostics", 1e-3, 1e6) * NS_PER_S
        )
        vessel = load_vessel(vessel_file)
        self.law = build_law(self.law_name, vessel, self.path, **settings)
        self.actuation = self._declare_actuation(d, vessel)
        self.wrench_pub = self.create_publisher(WrenchStamped, CONTROL_WRENCH_TOPIC, WRITER_QOS)
        reply_pub = self.wrench_pub
        if self.actuation is not None:
            channels = self.actuation.actuators.channels
            self.command_pubs = [self.create_publisher(Float64, c.topic, WRITER_QOS) for c in channels]
            reply_pub = self.command_pubs[-1]  # the plant reads them all; it steps on the last
            self.actuation_pub = self.create_publisher(Float64MultiArray, ACTUATION_TOPIC, WRITER_QOS)
            labels = (
                ["stamp_s"]
                + [f"command_{c.name}" for c in channels]
                + [f"residual_{r}" for r in ("fx", "fy", "fz", "mx", "my", "mz")]
                + ["saturated"]
            )
            self.actuation_msg = Float64MultiArray()
            self.actuation_msg.layout.dim = [
                MultiArrayDimension(label=",".join(labels), size=len(labels), stride=len(labels))
            ]
        self.analysis_pub = self.create_publisher(Float64MultiArray, ANALYSIS_TOPIC, WRITER_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, WRITER_QOS)
        analysis = Float64MultiArray()
        n = len(ANALYSIS_LABELS)
        analysis.layout.dim = [MultiArrayDimension(label=",".join(ANALYSIS_LABELS), size=n, stride=n)]
        self.analysis = Float64ArrayEncoder(analysis)
        self.wrench = WrenchEncoder(self.body_frame_id)
        self._next_diagnostics_ns: int | None = None
        self.state_topic, self.control_period_ns = declare_state_input(d)
        self.odometry = OdometryAnswerer(self, self.on_odom, reply_pub, topic=self.state_topic)
        where = (
            f"path {self.path.curve} = 0 at {self.path.speed} m/s"
            if self.path
            else f"set point {settings['setpoint']}"
        )
        self.get_logger().info(
            f"baseline {self.law_name} ({self.law.label}); {where}; gains {self.law.gains}"
        )

    def _declare_actuation(self, d, vessel):
        """The `actuation` group: None for the ideal 6-DOF wrench (mode none)."""
        mode = d(
            "actuation.mode",
            "none",
            "none: the law's wrench on control/wrench; generalised: it allocated to the actuators",
            choices=("none", "generalised"),
        )
        actuator_file = d("actuation.actuator_file", "", "the actuator set; empty: the catamaran's")
        dt = d("actuation.dt", 0.01, "the plant's step, s: each command is held over it", 1e-4, 1.0)
        if mode == "none":
            return None
        # here, not at the top: allocation imports scipy, which a start without actuators skips
        from ship_plant.actuators import load_actuator_set
        from ship_plant.dynamics import ShipModel

        from .actuation import Actuation

        nominal = ShipModel(vessel)
        rho = float(nominal.vessel["rho_water"])
        return Actuation(load_actuator_set(actuator_file), mode, np.linalg.inv(nominal.M), rho, dt)

    def _publish_diagnostics(self, t_ns: int) -> None:
        status = DiagnosticStatus(
            name=f"{self.get_fully_qualified_name()}: baseline",
            hardware_id=DIAGNOSTICS_HARDWARE_ID,
            level=DiagnosticStatus.OK,
            message="ok",
        )
        values = {
            "sim_time_s": t_ns / NS_PER_S,
            "baseline.law": self.law_name,
            "baseline.label": self.law.label,
        }
        if self.path is not None:
            values |= {
                "path.curve": self.path.curve,
                "path.speed": self.path.speed,
                "path.direction": self.path.direction,
                "path.speed_constraint": "surge",
            }
        status.values = [
            KeyValue(key=k, value=f"{v:.6g}" if isinstance(v, float) else str(v)) for k, v in values.items()
        ]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = ns_to_stamp(t_ns)
        self.diag_pub.publish(msg)

    def on_odom(self, sample: OdometrySample) -> None:
        if self.control_period_ns and sample.stamp_ns % self.control_period_ns:
            return  # between control instants: the plant holds the last command
        x = sample.state
        t_ns = sample.stamp_ns
        tau = self.law.step(x, t_ns / NS_PER_S)
        self.wrench_pub.publish(self.wrench.encode(t_ns, tau))  # first: the plant waits for it
        if self.actuation is not None:  # the demand is on control/wrench; the plant steps on the commands
            step = self.actuation.step(tau, x[7:])
            allocation = step.allocation
            self.actuation_msg.data = [
                t_ns / NS_PER_S,
                *step.commands.tolist(),
                *allocation.residual.tolist(),
                allocation.n_saturated,
            ]
            self.actuation_pub.publish(self.actuation_msg)
            for pub, command in zip(self.command_pubs, step.commands, strict=True):
                pub.publish(Float64(data=float(command)))
        if self._next_diagnostics_ns is None or t_ns >= self._next_diagnostics_ns:
            self._publish_diagnostics(t_ns)
            self._next_diagnostics_ns = t_ns + self.diagnostics_period_ns
        self.analysis_pub.publish(self.analysis.encode([t_ns / NS_PER_S, *np.asarray(tau, float).tolist()]))


def main() -> None:
    run_node(BaselineControllerNode, "controller", drain_limit_s=1.0)


if __name__ == "__main__":
    main()
