"""The baseline controllers without ROS: guidance geometry, gain rules, signs, and sailing."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ship_controller.backstepping import LABEL, AdaptiveBackstepping, BacksteppingGains, error_poles
from ship_controller.baseline_laws import BASELINE_LAWS, build_law
from ship_controller.closed_loop import simulate_law
from ship_controller.dp_pid import DPPID, DPPIDGains
from ship_controller.guidance import AdaptiveLOS, Curve, ReferenceModel3, ssa
from ship_controller.path import PathSpec
from ship_controller.pid_autopilot import (
    HeadingPIDGains,
    HullTerms,
    LOSGains,
    LosPidAutopilot,
    LosPidGains,
    RollPDGains,
    SurgePIGains,
    bandwidth,
)
from ship_controller.sliding_mode import IntegralSMCGains, LosIsmcAutopilot, LosIsmcGains
from ship_plant.dynamics import ShipModel, make_state
from ship_plant.integration import state_to_eta
from ship_plant.vessel import load_vessel

VESSEL = load_vessel()
HULL = HullTerms.from_vessel(VESSEL)
R = 30.0
CIRCLE = PathSpec(f"x**2 + y**2 - {R * R}", 1.0, 1)
SINE = PathSpec("y - 5.0*sin(pi*x/40.0)", 1.5, 1)
# the scenarios' starts: on the curve, along the tangent, at u = U (circle_nominal, river_bend_nominal)
STARTS = {
    "circle": (CIRCLE, [R, 0.0, 0.0, 0.0, 0.0, -math.pi / 2], [1.0, 0.0, 0.0, 0.0, 0.0, -1.0 / R]),
    "sine": (SINE, [0.0, 0.0, 0.0, 0.0, 0.0, math.atan2(math.pi / 8, 1.0)], [1.5, 0.0, 0.0, 0.0, 0.0, 0.0]),
}
PATH_LAWS = ("los_pid", "los_ismc", "backstepping")


# ---- guidance --------------------------------------------------------------------------------


@pytest.mark.parametrize("direction", [1, -1])
def test_the_circle_s_tangent_curvature_and_cross_track(direction):
    curve = Curve(CIRCLE.curve, direction)
    # at (R, 0): the tangent d (f_y, -f_x) / |grad f| = d (0, -1): west for +1, east for -1
    p = curve.nearest(np.array([R + 1.0, R - 2.0]), np.array([0.0, 0.0]))
    assert p.x == pytest.approx([R, R]) and p.y == pytest.approx([0.0, 0.0], abs=1e-12)
    assert p.angle == pytest.approx([-direction * math.pi / 2] * 2)
    # +1 sails anticlockwise seen from above (NED: x up, y right): a port turn, kappa < 0
    assert p.curvature == pytest.approx([-direction / R] * 2)
    # outside the circle is to starboard when sailing west (+1), to port sailing east (-1)
    assert p.cross_track == pytest.approx([direction * 1.0, -direction * 2.0])
    assert p.curvature_rate == pytest.approx([0.0, 0.0], abs=1e-6)


def test_the_sine_s_curvature_is_the_graph_s():
    curve = Curve(SINE.curve, 1)
    xs = np.linspace(0.0, 80.0, 17)
    p = curve.nearest(xs, 5.0 * np.sin(np.pi * xs / 40.0))
    a, k = 5.0, np.pi / 40.0
    dy, ddy = a * k * np.cos(k * xs), -a * k * k * np.sin(k * xs)
    # y = g(x) sailed with x growing: kappa = g'' / (1 + g'^2)^1.5 (y east is to starboard of x north)
    assert p.curvature == pytest.approx(ddy / (1 + dy * dy) ** 1.5, abs=1e-12)
    assert p.angle == pytest.approx(np.arctan(dy), abs=1e-12)
    assert np.abs(p.cross_track).max() < 1e-12
    assert np.abs(p.curvature).max() == pytest.approx(1 / 32.4, rel=0.01)  # river_bend's least radius


def test_a_ship_to_starboard_is_steered_to_port():
    curve = Curve(CIRCLE.curve, 1)
    los = AdaptiveLOS(lookahead=5.0, adaptation=0.1)
    point = curve.nearest(R + 1.0, 0.0)  # 1 m to starboard, sailing west
    assert point.cross_track[0] == pytest.approx(1.0)
    assert los.heading(point)[0] == pytest.approx(-math.pi / 2 - math.atan(1 / 5.0))  # to port of pi_h
    los.update(point, 0.1)
    assert los.beta_hat[0] == pytest.approx(0.1 * 0.1 * 5.0 / math.hypot(5.0, 1.0))  # grows: more port


def test_the_reference_model_follows_a_ramp_without_lag_when_told_its_rate():
    rate, h = 0.05, 0.01
    fed, plain = ReferenceModel3(1.0), ReferenceModel3(1.0)
    fed.reset(0.0, rate)
    plain.reset(0.0, rate)
    for k in range(6000):
        fed.step(rate * k * h, h, rate)
        plain.step(rate * k * h, h)
    assert fed.psi[0] == pytest.approx(rate * 6000 * h, abs=1e-9)  # on the ramp: no lag
    assert fed.r[0] == pytest.approx(rate)
    # MSS's form (no rate fed forward) lags a ramp by (2 zeta + 1) / w times its rate
    assert rate * 6000 * h - plain.psi[0] == pytest.approx(3.0 * rate, rel=0.01)
    assert ssa(3 * math.pi) == pytest.approx(-math.pi)


# ---- the gain rules --------------------------------------------------------------------------


def test_bandwidth_of_a_baumgarte_pair():
    assert bandwidth(1.0, 2.0) == (1.0, 1.0)
    assert bandwidth(4.0, 4.0) == (2.0, 1.0)
    assert error_poles(1.0, 2.0) == (1.0, 1.0, 1.0)
    l1, l2, w = error_poles(2.0, 3.0)
    assert (l1, l2, w) == pytest.approx((1.0, 2.0, math.sqrt(2.0)))


def test_the_hull_terms_are_the_vessel_s():
    M = VESSEL.mass_matrix
    assert HULL.m66 == M[5, 5] == pytest.approx(668250.0 + 2140540.0)
    assert HULL.m11 == pytest.approx(33000.0 + 3300.0)
    assert HULL.g44 == pytest.approx(1000 * 9.81 * 33.0 * 7.11621)
    assert HULL.yaw_time_constant == pytest.approx(10.0, rel=1e-3)  # catamaran.yaml: T_yaw = 10 s


def _roots(*coefficients):
    return np.sort_complex(np.roots(coefficients))


def test_each_loop_places_the_poles_of_its_constraint():
    # heading: M66 s^2 + (N_r + K_d) s + K_p = M66 (s + 1)^2 at heading_alpha 1, heading_beta 2
    g = HeadingPIDGains.from_vessel(HULL, 1.0, 2.0)
    assert g.kp == pytest.approx(2.80879e6, rel=1e-6) and g.kd == pytest.approx(5.336701e6, rel=1e-6)
    assert _roots(HULL.m66, HULL.d66 + g.kd, g.kp) == pytest.approx([-1.0, -1.0], abs=1e-6)
    assert g.ti == 10.0
    # roll: M44 s^2 + (D44 + K_d) s + (G44 + K_p) = M44 (s + 2)^2 at the roll constraint's 4, 4
    r = RollPDGains.from_vessel(HULL, 4.0, 4.0)
    assert _roots(HULL.m44, HULL.d44 + r.kd, HULL.g44 + r.kp) == pytest.approx([-2.0, -2.0], abs=1e-6)
    assert r.kp < 0  # the hull's own roll stiffness is above 4 M44
    # surge: M11 s^2 + (d_u + K_p) s + K_i = M11 (s + 1)^2 linearised at U = 1 m/s
    s = SurgePIGains.from_vessel(HULL, 1.0, 1.0)
    d_u = HULL.d11 + 2 * HULL.q11
    assert _roots(HULL.m11, d_u + s.kp, s.ki) == pytest.approx([-1.0, -1.0], abs=1e-6)
    assert s.feed_forward == pytest.approx(42.3294 + 158.243)  # the resistance at 1 m/s
    # guidance: y'' + (U / Delta) y' + U gamma y at omega_path / 2 = 0.5 rad/s, critically damped
    los = LOSGains.from_path(SINE)
    assert los.lookahead == pytest.approx(1.5) and los.adaptation == pytest.approx(0.25 / 1.5)
    assert _roots(1.0, SINE.speed / los.lookahead, SINE.speed * los.adaptation) == pytest.approx([-0.5, -0.5])


def test_the_sliding_mode_and_backstepping_rules():
    g = IntegralSMCGains.from_vessel(HULL, 1.0, 2.0, max_turn_rate=0.1)
    assert g.lam == 1.0
    assert (1 + g.kd) / HULL.yaw_time_constant == pytest.approx(2.0)  # reaching rate = heading_beta
    assert g.k_sigma * HULL.d66 == pytest.approx(HULL.q66 * 0.01)  # covers N_|r|r r_max^2
    b = BacksteppingGains.from_vessel(VESSEL, SINE)
    M = np.diag(b.mass)
    assert b.k1 == pytest.approx([1.0, 1.0, 1.0])
    assert (b.k2 + b.linear) / M == pytest.approx([1.0, 1.0, 1.0])  # z2 decays at the same rate
    assert b.gamma == pytest.approx(b.k2 / 10.0)
    d = DPPIDGains.from_vessel(VESSEL, [0.0, 0.0, 0.0], 1.0, 2.0)
    M3 = np.diag(VESSEL.mass_matrix)[[0, 1, 5]]
    assert d.kp == pytest.approx(M3) and d.ki == pytest.approx(M3 / 10) and d.filter_time == 5.0
    assert (d.kd + VESSEL.linear_damping[[0, 1, 5]]) == pytest.approx(2 * M3)


# ---- signs -----------------------------------------------------------------------------------


def _on_circle(offset: float, nu=(1.0, 0.0, 0.0, 0.0, 0.0, -1.0 / R), phi: float = 0.0):
    return make_state([R + offset, 0.0, 0.0, phi, 0.0, -math.pi / 2], list(nu))


@pytest.mark.parametrize("law", ["los_pid", "los_ismc"])
def test_the_autopilots_steer_a_ship_to_starboard_to_port_and_hold_roll(law):
    tau_out = build_law(law, VESSEL, CIRCLE).step(_on_circle(+0.5), 0.0)
    tau_on = build_law(law, VESSEL, CIRCLE).step(_on_circle(0.0), 0.0)
    tau_in = build_law(law, VESSEL, CIRCLE).step(_on_circle(-0.5), 0.0)
    assert tau_out[5] < tau_on[5] < tau_in[5]  # more port yaw moment the further to starboard
    assert tau_on[1] == tau_on[2] == tau_on[4] == 0.0  # underactuated: X, K, N only
    heeled = build_law(law, VESSEL, CIRCLE).step(_on_circle(0.0, phi=0.05), 0.0)
    # a starboard heel: hull and PD together right it with the stiffness M44 w^2 (w = 2 rad/s)
    restoring = -HULL.g44 * math.sin(0.05) + (heeled[3] - tau_on[3])
    assert restoring == pytest.approx(-HULL.m44 * 4.0 * 0.05, rel=1e-3)
    slow = build_law(law, VESSEL, CIRCLE).step(_on_circle(0.0, nu=(0.5, 0, 0, 0, 0, -1 / R)), 0.0)
    assert slow[0] > tau_on[0] > 0  # below speed: more thrust; at speed: the resistance


def test_backstepping_pushes_a_ship_to_starboard_to_port():
    law = AdaptiveBackstepping(BacksteppingGains.from_vessel(VESSEL, CIRCLE), CIRCLE)
    assert law.label == LABEL == "stand-in for the paper's ref. [37]"
    on = AdaptiveBackstepping(BacksteppingGains.from_vessel(VESSEL, CIRCLE), CIRCLE).step(
        _on_circle(0.0), 0.0
    )
    out = law.step(_on_circle(0.5), 0.0)
    assert out[1] < on[1]  # sway force to port


def test_dp_pid_pulls_towards_its_set_point():
    gains = DPPIDGains.from_vessel(VESSEL, [0.0, 0.0, 0.0])
    law = DPPID(gains)
    law.eta_d = np.zeros(3)  # at the set point already: no filter transient
    tau = law.step(make_state([1.0, -1.0, 0.0, 0.0, 0.0, 0.1], np.zeros(6)), 0.0)
    assert tau[0] < 0 and tau[1] > 0 and tau[5] < 0  # north of it, west of it, turned to starboard


def test_laws_by_name():
    assert BASELINE_LAWS == ("los_pid", "los_ismc", "backstepping", "dp_pid")
    with pytest.raises(ValueError, match="path.curve"):
        build_law("los_pid", VESSEL, None)
    with pytest.raises(ValueError, match="one of"):
        build_law("mpc", VESSEL, CIRCLE)
    assert isinstance(build_law("los_pid", VESSEL, CIRCLE).law, LosPidAutopilot)
    assert isinstance(build_law("los_ismc", VESSEL, CIRCLE).law, LosIsmcAutopilot)
    assert LosPidGains.from_vessel(VESSEL, CIRCLE).los == LosIsmcGains.from_vessel(VESSEL, CIRCLE).los


# ---- sailing the circle and the sine river, nominal --------------------------------------------

DURATION = 30.0  # s; the last quarter is scored


@pytest.fixture(scope="module")
def plant():
    return ShipModel(VESSEL)


@pytest.mark.parametrize("task", ["circle", "sine"])
@pytest.mark.parametrize("law", PATH_LAWS)
def test_each_path_baseline_sails_the_task(plant, law, task):
    spec, pose, velocity = STARTS[task]
    controller = build_law(law, VESSEL, spec)
    run = simulate_law(plant, controller.step, make_state(pose, velocity), 0.01, DURATION)
    assert len(run.t) == round(DURATION / 0.01) + 1 and np.all(np.isfinite(run.states))
    curve = Curve(spec.curve, spec.direction)
    late = run.late()
    cross = curve.nearest(run.states[late, 0], run.states[late, 1]).cross_track
    assert np.abs(cross).max() <= 0.1
    eta = state_to_eta(run.states[late])
    assert np.abs(eta[:, 3]).max() <= 1e-3  # roll held
    assert np.abs(run.states[late, 7] - spec.speed).max() <= 0.05  # at speed


# ---- batch-first: a stack of N laws is N laws ---------------------------------------------------


@pytest.mark.parametrize("law", list(BASELINE_LAWS))
def test_a_stack_of_laws_steps_each_ship_as_its_own_law_bit_for_bit(plant, law):
    """Three ships, each its own start and gains (speeds, roll pair, set point), stepped as one stack
    of three and each alone through 2 s of closed loop: the same wrench and states, bit for bit."""
    from ship_controller.baseline_laws import stack_laws
    from ship_plant.integration import rk4_step

    def one(i):
        spec = PathSpec(SINE.curve, [1.5, 1.2, 1.0][i], 1)
        return build_law(law, VESSEL, spec, roll_alpha=[4.0, 2.0, 6.0][i], setpoint=(1.0 * i, -0.5, 0.1 * i))

    starts = [
        make_state(
            [0.3 * i, -0.2 * i, 0.0, 0.02 * i, 0.0, 0.37 + 0.05 * i], [1.5 - 0.2 * i, 0.1, 0, 0, 0, 0.01]
        )
        for i in range(3)
    ]
    alone = []
    for i in range(3):
        run = simulate_law(plant, one(i).step, starts[i], 0.01, 2.0)
        alone.append(run)
    stacked = stack_laws([one(i) for i in range(3)])
    assert stacked.ships == 3
    X = np.array(starts)
    for k in range(len(alone[0].t)):
        tau = stacked.step_batch(X, alone[0].t[k])  # simulate_law's t: k dt_ns / 1e9
        for i in range(3):
            assert np.array_equal(tau[i], alone[i].wrench[k]), (law, k, i, tau[i] - alone[i].wrench[k])
            assert np.array_equal(X[i], alone[i].states[k]), (law, k, i)
        X = np.array([rk4_step(plant.state_derivative, X[i], tau[i], 0.01, 1) for i in range(3)])
    assert np.abs(alone[0].wrench).max() > 0
    if law != "dp_pid":
        with pytest.raises(ValueError, match="different laws or curves"):
            stack_laws([build_law(law, VESSEL, CIRCLE), build_law(law, VESSEL, SINE)])
    stepped = one(0)
    stepped.step(starts[0], 0.0)
    with pytest.raises(ValueError, match="not stepped"):
        stack_laws([stepped, one(1)])
