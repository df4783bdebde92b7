"""The controller node: answers each /ship/odom with Q^c + Q^u on /ship/control/wrench.

Every output is stamped with the odometry stamp it answers, which is what the plant's
lockstep waits for.  For analysis it also publishes, in one message per step on
control/analysis, Q^c, Q^u and the constraint errors: [stamp_s, constraint_fx ..
constraint_mz (Q^c, body frame), uncertainty_fx .. uncertainty_mz (Q^u), h, h_rate per
constraint, conditioning, residual], the labels comma-separated in layout.dim[0].label
(one message instead of three: each message costs every reader and writer more than its
data, see docs/performance.md, "The graph's speed").

With `path.curve` set, the `path` group (ship_controller.path) adds the constraints path,
heading and speed after the user's `constraints.*`.  On /diagnostics (hardware_id
ship_controller, at the first step and every `diagnostics_period` of simulated time) it
reports the worst conditioning and residual of the fundamental equation since the last
report, the constraint names and the path group (what the analysis reads the curve from);
near-conflicting constraints (sigma_min / sigma_max < conflict_tolerance) make the status
WARN and log a warning, at most once per second.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension

from ship_graph.cdr import Float64ArrayEncoder, OdometrySample, WrenchEncoder
from ship_graph.lifecycle import run_node
from ship_graph.messages import NS_PER_S, ns_to_stamp
from ship_graph.odometry import OdometryAnswerer, declare_state_input
from ship_graph.parameters import declare, on_set_parameters
from ship_graph.topics import BODY_FRAME_ID, CONTROL_WRENCH_TOPIC, DEFAULT_NAMESPACE, WRITER_QOS
from ship_plant.actuators import load_actuator_set
from ship_plant.dynamics import ShipModel
from ship_plant.vessel import load_vessel

from .constraints import CompiledConstraints, Constraint, ConstraintError
from .control_law import ConstrainedMotionController
from .fundamental_equation import DEFAULT_TOLERANCE
from .path import PATH_CONSTRAINT_NAMES, PathSpec, declare_path
from .uncertainty_control import (
    DISCRETISATIONS,
    SWITCHING_FUNCTIONS,
    CompensationGains,
    UncertaintyCompensator,
)

ANALYSIS_TOPIC = "control/analysis"
# actuation.mode generalised|constraints: per step [stamp_s, command per channel, residual
# per row (6 generalised, or one per constraint), saturated force variables], labelled
ACTUATION_TOPIC = "control/actuation"
DIAGNOSTICS_TOPIC = "/diagnostics"
DIAGNOSTICS_HARDWARE_ID = "ship_controller"  # what the analysis looks for in /diagnostics
WRENCH_LABELS = ("fx", "fy", "fz", "mx", "my", "mz")  # a wrench part's labels: {part}_fx, ...
# the wrench parts of control/analysis, after stamp_s: Q^c, Q^u
WRENCH_PARTS = ("constraint", "uncertainty")
# after the constraints' [h, h_rate] pairs in control/analysis
SOLVER_LABELS = ("conditioning", "residual")


def analysis_labels(constraint_names: list[str]) -> list[str]:
    """The labels of control/analysis's data, in order."""
    labels = ["stamp_s"] + [f"{part}_{c}" for part in WRENCH_PARTS for c in WRENCH_LABELS]
    labels += [f"{n}{suffix}" for n in constraint_names for suffix in ("", "_rate")]
    return labels + list(SOLVER_LABELS)


# The paper's constraints (eqs. 20-22): roll held at zero, the path y = x^2.  The paper
# gives no alpha, beta: critically damped pairs, alpha = w^2, beta = 2 w, with w = 2 rad/s
# for roll and w = 1 rad/s for the path.
DEFAULT_CONSTRAINTS = {"roll": ("phi", 4.0, 4.0), "path": ("x**2 - y", 1.0, 2.0)}


class ControllerNode(Node):
    def __init__(self, **node_options) -> None:
        super().__init__("controller", namespace=DEFAULT_NAMESPACE, **node_options)
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        vessel_file = d("vessel_file", "", "vessel parameter file of the nominal model; empty: the catamaran")
        self.body_frame_id = d("body_frame_id", BODY_FRAME_ID, "frame id of the published wrenches (FRD)")
        names = d("constraints.names", list(DEFAULT_CONSTRAINTS), "names of the constraints, in order")
        constraints = []
        for name in names:
            expr, alpha, beta = DEFAULT_CONSTRAINTS.get(name, ("", 1.0, 2.0))
            constraints.append(
                Constraint(
                    name=name,
                    expression=d(f"constraints.{name}.expression", expr, "h(eta, t) or g(eta, nu, t), = 0"),
                    alpha=d(
                        f"constraints.{name}.alpha", alpha, "stabilisation alpha, 1/s^2 (eq. 22)", 0.0, 1e6
                    ),
                    beta=d(f"constraints.{name}.beta", beta, "stabilisation beta, 1/s (eq. 22)", 0.0, 1e6),
                )
            )
        self.path = self._declare_path(d)
        if self.path is not None:
            clash = sorted(set(names) & set(PATH_CONSTRAINT_NAMES))
            if clash:
                raise ConstraintError(
                    f"path.curve adds the constraints {', '.join(PATH_CONSTRAINT_NAMES)}: "
                    f"rename {', '.join(f'constraints.{n}' for n in clash)}"
                )
        # a set built before (the same text) loads its kernels without sympy (constraints.py)
        self.compiled = CompiledConstraints.cached(constraints, self.path)
        constraints = self.compiled.constraints
        nominal = ShipModel(load_vessel(vessel_file))

        # Every parameter is declared whether Q^u is on or not, so a file is checked the same way.
        self.compensation = d("compensation.enabled", True, "add Q^u (false reproduces Fig. 9)")
        defaults = CompensationGains()
        dyn = lambda *a, **k: declare(self, *a, dynamic=True, **k)  # noqa: E731 (set while running)
        gains = CompensationGains(
            n=d("compensation.n", defaults.n, "n of eq. 37: generalised coordinates", 1, 6),
            k=dyn("compensation.k", defaults.k, "k of eq. 37-38, 1/s", 1e-6, 1e6),
            sigma=dyn("compensation.sigma", defaults.sigma, "sigma of eq. 37", 1e-9, 1e6),
            beta0=dyn("compensation.beta0", defaults.beta0, "beta0 of eq. 42-43", 0.0, 1e9),
            gamma=dyn("compensation.gamma", defaults.gamma, "Gamma, bound of eq. 39, m/s^2", 0.0, 1e9),
            alpha_c=dyn("compensation.alpha_c", defaults.alpha_c, "alpha_c of eq. 37", 1e-9, 1e9),
            alpha0=dyn("compensation.alpha0", defaults.alpha0, "alpha0 of eq. 40", 1e-9, 1.0),
            epsilon=dyn("compensation.epsilon", defaults.epsilon, "epsilon of eq. 37", 1e-12, 1e6),
        )
        switching = d(
            "compensation.switching", "cube", "switching function f of G(s)", choices=SWITCHING_FUNCTIONS
        )
        form = d(
            "compensation.discretisation",
            "implicit",
            "implicit (backward Euler, stable at 100 Hz) or explicit (the paper's, diverges)",
            choices=DISCRETISATIONS,
        )
        bound = d("compensation.mass_uncertainty_bound", 0.2, "assumed |deltaM| / M for eq. 40-41", 0.0, 10.0)
        compensator = UncertaintyCompensator(nominal.M, gains, switching, form) if self.compensation else None
        if self.compensation:
            margin = gains.gain_condition_margin(bound)
            log = self.get_logger().info if margin >= 0 else self.get_logger().warning
            log(
                f"gain condition (eq. 40) margin 1 - n sigma ||Mbar|| - alpha0 = {margin:.4g} "
                f"for deltaM/M = {bound}{'' if margin >= 0 else ': not met (as in the paper)'}"
            )
        margin = d(
            "singular_pitch_margin",
            0.01,
            "rad: within this of theta = +-90 deg (Euler rates singular) no Q^c is applied",
            1e-9,
            0.5,
        )
        self.conflict_tolerance = d(
            "conflict_tolerance",
            DEFAULT_TOLERANCE,
            "sigma_min / sigma_max of the equilibrated constraint rows below which the fundamental "
            "equation damps a direction (near-conflicting constraints: a bounded compromise, a warning)",
            1e-12,
            0.5,
        )
        self.diagnostics_period_ns = round(
            d("diagnostics_period", 1.0, "simulated s between /diagnostics", 1e-3, 1e6) * NS_PER_S
        )
        self.controller = ConstrainedMotionController(
            nominal, self.compiled, compensator, margin, self.conflict_tolerance
        )
        self.compensator = compensator
        on_set_parameters(self, self._set_gains)

        self.actuation = self._declare_actuation(d, nominal)
        # control/wrench: what the plant applies (actuation.mode none), else the demand, for analysis
        self.wrench_pub = self.create_publisher(WrenchStamped, CONTROL_WRENCH_TOPIC, WRITER_QOS)
        reply_pub = self.wrench_pub
        if self.actuation is not None:
            self.command_pubs = [
                self.create_publisher(Float64, c.topic, WRITER_QOS) for c in self.actuation.actuators.channels
            ]
            reply_pub = self.command_pubs[-1]  # the plant reads them all; it steps on the last
            self.actuation_pub = self.create_publisher(Float64MultiArray, ACTUATION_TOPIC, WRITER_QOS)
            self.actuation_msg = Float64MultiArray()
            labels = self._actuation_labels()
            self.actuation_msg.layout.dim = [
                MultiArrayDimension(label=",".join(labels), size=len(labels), stride=len(labels))
            ]
        self.analysis_pub = self.create_publisher(Float64MultiArray, ANALYSIS_TOPIC, WRITER_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, WRITER_QOS)
        self._next_diagnostics_ns: int | None = None
        self._reset_worst()
        labels = analysis_labels(self.compiled.names)
        analysis = Float64MultiArray()
        analysis.layout.dim = [
            MultiArrayDimension(label=",".join(labels), size=len(labels), stride=len(labels))
        ]
        self.analysis = Float64ArrayEncoder(analysis)
        self.wrench = WrenchEncoder(self.body_frame_id)
        self.state_topic, self.control_period_ns = declare_state_input(d)
        self.odometry = OdometryAnswerer(self, self.on_odom, reply_pub, topic=self.state_topic)
        actuated = "off: the ideal 6-DOF force on control/wrench"
        if self.actuation is not None:
            actuated = (
                f"{self.actuation.mode}, {len(self.actuation.actuators.actuators)} actuators of "
                f"{self.actuation.actuators.source}"
            )
        self.get_logger().info(
            f"constraints {'; '.join(f'{c.name}: {c.expression} = 0' for c in constraints)}; "
            f"Q^u {'on' if self.compensation else 'off'}; actuation {actuated}"
        )

    def _declare_actuation(self, d, nominal: ShipModel):
        """The `actuation` group (ship_controller.actuation): None for the ideal 6-DOF force."""
        # here, not at the top: allocation imports scipy, which a start without actuators skips
        from .actuation import ACTUATION_MODES, Actuation
        from .allocation import SOLVERS

        mode = d(
            "actuation.mode",
            "none",
            "none: Q^c + Q^u on control/wrench (the paper); generalised: Q^c + Q^u allocated to "
            "the actuators; constraints: the fundamental equation solved for actuator forces",
            choices=("none", *ACTUATION_MODES),
        )
        actuator_file = d("actuation.actuator_file", "", "the actuator set; empty: the catamaran's")
        dt = d("actuation.dt", 0.01, "the plant's step, s: each command is held over it", 1e-4, 1.0)
        solver = d("actuation.solver", "auto", "the allocation's QP solver", choices=("auto", *SOLVERS))
        if mode == "none":
            return None
        weights = [
            d(
                f"actuation.weights.{name}",
                1.0,
                "mode constraints: this constraint's priority where not all can be met (rows "
                "equilibrated, so unit-free)",
                1e-9,
                1e9,
            )
            for name in self.compiled.names
        ]
        rho = float(nominal.vessel["rho_water"])
        actuators = load_actuator_set(actuator_file)
        return Actuation(actuators, mode, np.linalg.inv(nominal.M), rho, dt, solver, np.array(weights))

    def _actuation_labels(self) -> list[str]:
        """The labels of control/actuation's data, in order."""
        a = self.actuation
        rows = self.compiled.names if a.mode == "constraints" else list(WRENCH_LABELS)
        return (
            ["stamp_s"]
            + [f"command_{c.name}" for c in a.actuators.channels]
            + [f"residual_{r}" for r in rows]
            + ["saturated"]
        )

    def _declare_path(self, d) -> PathSpec | None:
        """The `path` group (ship_controller.path): None when path.curve is empty."""
        return declare_path(d)

    def _reset_worst(self) -> None:
        self._worst_conditioning, self._worst_residual, self._damped_steps = 1.0, 0.0, 0
        if self.actuation is not None:
            rows = len(self.compiled.names) if self.actuation.mode == "constraints" else 6
            self._worst_actuation_residual = np.zeros(rows)
            self._saturated_steps = np.zeros(self.actuation.actuators.n_forces, dtype=int)

    def _publish_diagnostics(self, t_ns: int) -> None:
        """Worst conditioning and residual since the last one, the constraint set and the path."""
        damped = self._damped_steps > 0
        status = DiagnosticStatus(
            name=f"{self.get_fully_qualified_name()}: constraints",
            hardware_id=DIAGNOSTICS_HARDWARE_ID,
            level=DiagnosticStatus.WARN if damped else DiagnosticStatus.OK,
            message=(
                f"near-conflicting constraints at {self._damped_steps} steps: a damped compromise"
                if damped
                else "ok"
            ),
        )
        values = {
            "sim_time_s": t_ns / NS_PER_S,
            "constraints": ",".join(self.compiled.names),
            "conditioning_min": self._worst_conditioning,
            "residual_max": self._worst_residual,
            "damped_steps": self._damped_steps,
            "conflict_tolerance": self.conflict_tolerance,
        }
        if self.actuation is not None:
            # since the last report: the worst |residual| per row and the steps each force
            # variable spent at a bound of its reach
            rows = self._actuation_labels()[1 + self.actuation.actuators.n_channels : -1]
            values["actuation.mode"] = self.actuation.mode
            values["actuation.actuator_file"] = self.actuation.actuators.source  # what the analysis reads
            values |= {
                f"actuation.{r}_max": float(v)
                for r, v in zip(rows, self._worst_actuation_residual, strict=True)
            }
            values |= {
                f"actuation.saturated_steps.{n}": int(k)
                for n, k in zip(self.actuation.actuators.force_names, self._saturated_steps, strict=True)
            }
        if self.path is not None:
            values |= {
                "path.curve": self.path.curve,
                "path.speed": self.path.speed,
                "path.direction": self.path.direction,
                "path.speed_constraint": self.path.speed_constraint,
            }
        status.values = [
            KeyValue(key=k, value=f"{v:.6g}" if isinstance(v, float) else str(v)) for k, v in values.items()
        ]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = ns_to_stamp(t_ns)
        self.diag_pub.publish(msg)
        self._reset_worst()

    def _set_gains(self, values: dict[str, object]) -> str | None:
        """The gains of Q^u (compensation.k, sigma, ...) take effect from the next step."""
        prefix = "compensation."
        gains = {name[len(prefix) :]: value for name, value in values.items() if name.startswith(prefix)}
        if gains and self.compensator is None:
            return "compensation.enabled is false: there is no Q^u whose gains could change"
        if gains:
            self.compensator.gains = replace(self.compensator.gains, **gains)
        return None

    def on_odom(self, sample: OdometrySample) -> None:
        if self.control_period_ns and sample.stamp_ns % self.control_period_ns:
            return  # between control instants: the plant holds the last command
        x = sample.state
        t = sample.stamp_ns / NS_PER_S
        out = self.controller.step(x, t)
        if out.singular:
            self.get_logger().warning(
                f"t = {t:.3f} s: pitch within singular_pitch_margin of +-90 deg: no Q^c",
                throttle_duration_sec=1.0,
            )
        if out.damped:
            self.get_logger().warning(
                f"t = {t:.3f} s: near-conflicting constraints: sigma_min / sigma_max = "
                f"{out.conditioning:.3g} < conflict_tolerance {self.conflict_tolerance:g}, "
                f"|A nu_dot - b| = {out.residual:.3g}: a damped least-squares compromise",
                throttle_duration_sec=1.0,
            )
        self._worst_conditioning = min(self._worst_conditioning, out.conditioning)
        self._worst_residual = max(self._worst_residual, out.residual)
        self._damped_steps += int(out.damped)
        t_ns = sample.stamp_ns
        if self._next_diagnostics_ns is None or t_ns >= self._next_diagnostics_ns:
            self._publish_diagnostics(t_ns)
            self._next_diagnostics_ns = t_ns + self.diagnostics_period_ns
        if self.actuation is None:
            # first: the plant steps on as soon as this arrives; the analysis while it integrates
            self.wrench_pub.publish(self.wrench.encode(t_ns, out.total))
            self._publish_analysis(t, out)
            return
        self.wrench_pub.publish(self.wrench.encode(t_ns, out.total))  # the demand
        step = self.actuation.step(out.total, x[7:], out.constraints.A)
        if self.compensator is not None:  # no wind-up of Q^u for what the actuators cannot give
            self.compensator.condition_on_applied(step.expected - out.total)
        allocation = step.allocation
        self._worst_actuation_residual = np.maximum(
            self._worst_actuation_residual, np.abs(allocation.residual)
        )
        self._saturated_steps += allocation.saturated
        self.actuation_msg.data = [
            t,
            *step.commands.tolist(),
            *allocation.residual.tolist(),
            allocation.n_saturated,
        ]
        self.actuation_pub.publish(self.actuation_msg)
        for pub, command in zip(self.command_pubs, step.commands, strict=True):  # the plant steps on the last
            pub.publish(Float64(data=float(command)))
        self._publish_analysis(t, out)

    def _publish_analysis(self, t: float, out) -> None:
        """control/analysis: after what the plant waits for, so that it is off the lockstep's path."""
        data = [
            t,
            *out.constraint_force.tolist(),
            *out.uncertainty_force.tolist(),
            *np.column_stack([out.constraints.value, out.constraints.rate]).ravel().tolist(),
            out.conditioning,
            out.residual,
        ]
        self.analysis_pub.publish(self.analysis.encode(data))


def main() -> None:
    run_node(ControllerNode, "controller", drain_limit_s=1.0)


if __name__ == "__main__":
    main()
