"""The path group (ship_controller.path): its constraints, the conflict handling, and a property
test that the in-process loop sails random curves (lines, circles, parabolas, sines)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ship_controller.closed_loop import simulate
from ship_controller.constraints import CompiledConstraints, Constraint, ConstraintError
from ship_controller.control_law import ConstrainedMotionController
from ship_controller.path import (
    PathSpec,
    closest_points,
    cross_track_error,
    heading_error,
    path_constraints,
    unit_tangent,
)
from ship_plant.dynamics import ShipModel, make_state
from ship_plant.integration import state_to_eta
from ship_plant.vessel import load_vessel

NOMINAL = ShipModel(load_vessel())
ROLL = Constraint("roll", "phi", 4.0, 4.0)


def numeric(curve: str):
    """f and its gradient as numpy functions of x, y (the analysis has the same, in ship_recorder.frames)."""
    import sympy as sp

    from ship_controller.constraints import ETA
    from ship_controller.path import curve_expression

    expr, (x, y) = curve_expression(curve), ETA[:2]
    f = sp.lambdify((x, y), expr, modules="numpy")
    g = sp.lambdify((x, y), [sp.diff(expr, x), sp.diff(expr, y)], modules="numpy")

    def gradient(xs, ys):
        return tuple(np.broadcast_to(np.asarray(c, float), np.broadcast(xs, ys).shape) for c in g(xs, ys))

    return (
        lambda xs, ys: np.broadcast_to(np.asarray(f(xs, ys), float), np.broadcast(xs, ys).shape)
    ), gradient


def test_heading_and_speed_on_a_line_are_the_hand_derived_ones():
    # f = y - x tan(a): the line through 0 at angle a from north; direction +1 runs along
    # (f_y, -f_x) = (1, tan a): heading psi_t = a.
    a = 0.3
    compiled = CompiledConstraints(path_constraints(PathSpec(f"y - x*{float(np.tan(a))!r}", 1.5, 1)))
    rng = np.random.default_rng(0)
    for _ in range(10):
        eta = rng.uniform(-2, 2, 6) * [1, 1, 1, 0.2, 0.2, 1]
        nu = rng.normal(size=6)
        ev = compiled.evaluate(eta, nu, 0.0)
        assert ev.value[1] == pytest.approx(np.sin(a - eta[5]), abs=1e-12)  # heading: sin(psi_t - psi)
        from ship_plant.kinematics import Rzyx

        p_dot = Rzyx(*eta[3:]) @ nu[:3]
        t = np.array([np.cos(a), np.sin(a)])
        assert ev.value[2] == pytest.approx(t @ p_dot[:2] - 1.5, abs=1e-12)  # speed along the path
        np.testing.assert_allclose(ev.A[2], np.r_[t @ Rzyx(*eta[3:])[:2], 0, 0, 0], atol=1e-12)


def test_heading_has_no_wrap_and_is_zero_also_sailing_the_other_way():
    compiled = CompiledConstraints(path_constraints(PathSpec("y", 1.0, 1)))  # along north
    for psi, expected in (
        (0.0, 0.0),
        (np.pi, 0.0),
        (-np.pi, 0.0),
        (0.5, -np.sin(0.5)),
        (2 * np.pi - 0.1, np.sin(0.1)),
    ):
        ev = compiled.evaluate(np.r_[0, 0, 0, 0, 0, psi], np.zeros(6), 0.0)
        assert ev.value[1] == pytest.approx(np.sin(-psi), abs=1e-12) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(
    "spec,message",
    [
        (PathSpec("x**2 - z"), "x and y only"),
        (PathSpec("x + u"), "x and y only"),
        (PathSpec("3.0"), "does not depend"),
        (PathSpec("x**2 - y", direction=0), "direction"),
        (PathSpec("x**2 - y", speed_constraint="sideways"), "speed_constraint"),
        (PathSpec("x**2 - import"), "path"),
    ],
)
def test_a_bad_path_group_is_refused_naming_it(spec, message):
    with pytest.raises(ConstraintError, match=message):
        path_constraints(spec)


def test_cross_track_error_is_the_distance_not_f():
    # A circle of radius 5: |f| / |grad f| is only a first-order distance; the projection is exact.
    f, gradient = numeric("x**2 + y**2 - 25.0")
    angle = np.linspace(0, 2 * np.pi, 50)
    for offset in (1e-6, 0.01, 0.5, -2.0):
        xs, ys = (5 + offset) * np.cos(angle), (5 + offset) * np.sin(angle)
        np.testing.assert_allclose(cross_track_error(f, gradient, xs, ys), offset, rtol=1e-9, atol=1e-12)
    first_order = np.abs(f(6.0, 0.0)) / 12.0
    assert first_order == pytest.approx(11 / 12)  # against the true 1.0


def test_heading_error_is_the_signed_angle_to_the_tangent():
    _, gradient = numeric("y")  # the x axis; direction +1: north
    psi = np.array([0.0, 0.2, -0.2, 3.0, np.pi])
    error = heading_error(gradient, 0 * psi, 0 * psi, psi, 1)
    np.testing.assert_allclose(error[:4], [0, -0.2, 0.2, -3.0], atol=1e-15)
    assert abs(error[4]) == pytest.approx(np.pi)  # 180 deg off: the heading constraint is 0 there


# --- near-conflicting constraints: roll + path + surge + zero sway ------------------------------


def conflicting_set() -> CompiledConstraints:
    return CompiledConstraints(
        [
            ROLL,
            Constraint("path", "x**2 - y", 1.0, 2.0),
            Constraint("surge", "u - 1.0", 0.0, 1.0),
            Constraint("sway", "v", 0.0, 1.0),
        ]
    )


def test_roll_path_surge_and_zero_sway_give_a_bounded_compromise():
    """The path row lies in the span of the u and v rows: plain pinv gave |Q^c| = 4.7e12 N and
    NaN within 0.03 s; the damped solution stays bounded, flags the conflict, does not diverge."""
    controller = ConstrainedMotionController(NOMINAL, conflicting_set())
    x0 = make_state([3.095, 9.0, 0.0, 0.0, 0.0, 0.0], np.zeros(6))
    run = simulate(NOMINAL, controller, x0, 0.01, 30.0)
    assert np.all(np.isfinite(run.states)) and np.all(np.isfinite(run.constraint_force))
    norm = np.linalg.norm(run.constraint_force, axis=1)
    assert norm.max() < 1e5  # N, N m: 2.7e4 measured
    assert run.conditioning.max() < controller.constraint_force.tolerance  # flagged at every step
    assert run.residual.max() > 1.0  # the compromise: the constraints are not all met, and it says so
    eta = np.array([state_to_eta(x) for x in run.states])
    assert (
        np.abs(eta[:, 2]).max() < 0.5 and np.abs(eta[:, 3:5]).max() < 1e-2
    )  # no heave, pitch or roll run-away
    assert np.abs(run.states[:, 7:]).max() < 5.0  # bounded velocities
    out = controller.step(run.states[-1], run.t[-1])
    assert out.damped and 0.0 <= out.conditioning < 1e-2


def test_plain_pseudo_inverse_blows_up_on_the_same_set():
    """The reason for the damping, measured: numpy's default pinv on the first steps."""
    compiled = conflicting_set()
    controller = ConstrainedMotionController(NOMINAL, compiled)
    force = controller.constraint_force
    x = make_state([3.095, 9.0, 0.0, 0.0, 0.0, 0.0], np.zeros(6))
    from ship_plant.integration import rk4_step
    from ship_plant.kinematics import quaternion_to_rotation

    peak = 0.0
    with np.errstate(all="ignore"):
        for k in range(5):
            eta, nu = state_to_eta(x), x[7:]
            ev = compiled.evaluate(eta, nu, 0.01 * k)
            Q = NOMINAL.model_forces(x[:3], quaternion_to_rotation(x[3:7]), nu)
            try:
                B_plus = np.linalg.pinv(ev.A @ force.M_inv_half)
            except np.linalg.LinAlgError:  # NaN by now
                peak = np.inf
                break
            Qc = force.M_half @ (B_plus @ (ev.b - ev.A @ (force.M_inv @ Q)))
            peak = max(peak, float(np.nan_to_num(np.linalg.norm(Qc), nan=np.inf)))
            x = rk4_step(NOMINAL.state_derivative, x, Qc, 0.01)
    assert peak > 1e9


# --- property: random curves, started on the curve and on the tangent --------------------------


@st.composite
def curves(draw):
    """(f(x, y) text, a start point on f = 0): lines, circles, parabolas, sines, gentle enough
    (curvature <= 0.1 1/m) for a 33 t catamaran at up to 2 m/s."""
    kind = draw(st.sampled_from(["line", "circle", "parabola", "sine"]))
    x0, y0 = draw(st.floats(-50, 50)), draw(st.floats(-50, 50))
    if kind == "line":
        a = draw(st.floats(-np.pi, np.pi))
        return f"-{float(np.sin(a))!r}*(x - {x0!r}) + {float(np.cos(a))!r}*(y - {y0!r})", (x0, y0)
    if kind == "circle":
        radius, a = draw(st.floats(10.0, 100.0)), draw(st.floats(-np.pi, np.pi))
        text = f"(x - {x0!r})**2 + (y - {y0!r})**2 - {radius * radius!r}"
        return text, (x0 + radius * float(np.cos(a)), y0 + radius * float(np.sin(a)))
    if kind == "parabola":
        k, xs = draw(st.floats(0.005, 0.05)), draw(st.floats(-10, 10))
        return f"y - {y0!r} - {k!r}*(x - {x0!r})**2", (x0 + xs, y0 + k * xs * xs)
    amplitude, wavelength = draw(st.floats(1.0, 10.0)), draw(st.floats(40.0, 200.0))
    w = float(2 * np.pi / wavelength)
    amplitude = float(min(amplitude, 0.1 / w**2))
    xs = draw(st.floats(-50, 50))
    return f"y - {y0!r} - {amplitude!r}*sin({w!r}*x)", (xs, y0 + amplitude * float(np.sin(w * xs)))


def start_on_tangent(curve: str, point, direction: int, speed: float):
    """The 13-state on the curve, heading along the tangent, at the set speed, turning with it."""
    f, gradient = numeric(curve)
    x, y = (np.array([c]) for c in closest_points(f, gradient, *point))
    tx, ty = unit_tangent(*gradient(x, y), direction)
    ds = 1e-3  # the tangent's rate of turn along the curve, by a finite difference
    x2, y2 = closest_points(f, gradient, x + ds * tx, y + ds * ty)
    tx2, ty2 = unit_tangent(*gradient(x2, y2), direction)
    turn = np.arctan2(tx * ty2 - ty * tx2, tx * tx2 + ty * ty2)[0] / ds
    psi = np.arctan2(ty, tx)[0]
    return make_state([x[0], y[0], 0, 0, 0, psi], [speed, 0, 0, 0, 0, speed * turn])


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(curve=curves(), direction=st.sampled_from([1, -1]), speed=st.floats(0.5, 2.0))
def test_the_in_process_loop_sails_random_curves(curve, direction, speed):
    text, point = curve
    spec = PathSpec(text, speed, direction)
    controller = ConstrainedMotionController(NOMINAL, CompiledConstraints([ROLL, *path_constraints(spec)]))
    duration = 10.0
    run = simulate(NOMINAL, controller, start_on_tangent(text, point, direction, speed), 0.01, duration)
    assert np.all(np.isfinite(run.states))
    f, gradient = numeric(text)
    xs, ys = run.states[:, 0], run.states[:, 1]
    eta = np.array([state_to_eta(x) for x in run.states])
    late = run.late()
    # The sampled loop (Q^c held over each 10 ms step) lags a curvature that changes: 1.4e-4 m
    # seen on a sine of curvature up to 0.074 1/m at 2 m/s; the gentle parabola of the shipped
    # scenario stays below 2e-7 m (tests/test_sailing.py asks 1e-5).
    assert np.abs(cross_track_error(f, gradient, xs, ys)).max() < 1e-3
    assert np.abs(heading_error(gradient, xs, ys, eta[:, 5], direction)[late]).max() < 1e-3
    assert np.abs(eta[late, 3]).max() < 1e-5  # roll: the sampled (ZOH) loop, curvature changing
    distance = np.sum(np.hypot(np.diff(xs), np.diff(ys)))
    assert distance >= 0.99 * speed * duration
    assert run.conditioning.min() > 0.1  # well-conditioned: the exact fundamental equation
