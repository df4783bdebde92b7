"""Constraint rows derived by sympy against hand derivations (MATH.md) and finite differences."""

import numpy as np
import pytest

from ship_controller.constraints import CompiledConstraints, Constraint, ConstraintError
from ship_plant.kinematics import Rzyx, eulerang

rng = np.random.default_rng(3)
STATES = [(rng.uniform(-5, 5, 6) * [1, 1, 1, 0.2, 0.2, 1], rng.normal(0, 1, 6)) for _ in range(20)]
ALPHA, BETA = 3.0, 2.5


@pytest.fixture(scope="module")
def paper():
    return CompiledConstraints(
        [Constraint("roll", "phi", ALPHA, BETA), Constraint("path", "x**2 - y", ALPHA, BETA)]
    )


@pytest.mark.parametrize("eta,nu", STATES)
def test_roll_row_is_eq_27_with_its_hand_derived_b(paper, eta, nu):
    phi, theta = eta[3], eta[4]
    p, q, r = nu[3:]
    ev = paper.evaluate(eta, nu, 0.0)
    A = [0, 0, 0, 1, np.sin(phi) * np.tan(theta), np.cos(phi) * np.tan(theta)]
    np.testing.assert_allclose(ev.A[0], A, atol=1e-12)
    h_dot = A @ nu
    phi_dot, theta_dot = h_dot, q * np.cos(phi) - r * np.sin(phi)
    drift = (q * np.cos(phi) - r * np.sin(phi)) * np.tan(theta) * phi_dot + (
        q * np.sin(phi) + r * np.cos(phi)
    ) / np.cos(theta) ** 2 * theta_dot
    assert ev.b[0] == pytest.approx(-drift - BETA * h_dot - ALPHA * phi, rel=1e-10, abs=1e-10)
    assert ev.value[0] == pytest.approx(phi) and ev.rate[0] == pytest.approx(h_dot)


@pytest.mark.parametrize("eta,nu", STATES)
def test_path_row_is_the_rotated_gradient_with_the_b_of_math_md(paper, eta, nu):
    x, y = eta[:2]
    R = Rzyx(*eta[3:])
    grad = np.array([2 * x, -1.0, 0.0])
    ev = paper.evaluate(eta, nu, 0.0)
    np.testing.assert_allclose(ev.A[1], np.r_[grad @ R, 0, 0, 0], rtol=1e-12, atol=1e-12)
    v, w = nu[:3], nu[3:]
    x_dot = (R @ v)[0]
    h_dot = grad @ R @ v
    b = -2 * x_dot**2 - grad @ R @ np.cross(w, v) - BETA * h_dot - ALPHA * (x * x - y)
    assert ev.b[1] == pytest.approx(b, rel=1e-10, abs=1e-9)


def test_both_reduce_to_eqs_27_to_30_at_zero_attitude(paper):
    eta = np.array([3.095, 9.0, 0.0, 0.0, 0.0, 0.0])
    nu = np.array([1.2, -0.7, 0.0, 0.0, 0.0, 0.0])  # no rotation: the drift terms of eq. 30 only
    ev = paper.evaluate(eta, nu, 0.0)
    np.testing.assert_allclose(ev.A, [[0, 0, 0, 1, 0, 0], [2 * 3.095, -1, 0, 0, 0, 0]], atol=1e-15)
    h = 3.095**2 - 9.0
    h_dot = 2 * 3.095 * 1.2 + 0.7
    assert ev.b[1] == pytest.approx(-2 * 1.2**2 - BETA * h_dot - ALPHA * h, rel=1e-12)  # eq. 30 + eq. 22
    assert ev.b[0] == pytest.approx(0.0, abs=1e-15)


def test_second_derivative_matches_finite_differences_for_a_time_varying_constraint():
    c = CompiledConstraints([Constraint("mix", "x*sin(t) + y*z - cos(psi) + theta**2", 0.0, 0.0)])
    eta, nu, nu_dot = rng.normal(0, 0.3, 6), rng.normal(0, 1, 6), rng.normal(0, 1, 6)
    t, h = 0.7, 1e-5

    def h_dot_at(dt):
        # first-order Taylor step of eta and nu; h_dot is evaluated exactly at each point
        e = eta + dt * eulerang(eta) @ nu
        n = nu + dt * nu_dot
        return c.evaluate(e, n, t + dt).rate[0]

    h_ddot_fd = (h_dot_at(h) - h_dot_at(-h)) / (2 * h)
    ev = c.evaluate(eta, nu, t)
    assert ev.A[0] @ nu_dot - ev.b[0] == pytest.approx(h_ddot_fd, rel=1e-6)  # alpha = beta = 0


def test_velocity_level_constraint_rows():
    c = CompiledConstraints([Constraint("surge", "u - 2", alpha=0.0, beta=0.5)])
    ev = c.evaluate(np.zeros(6), np.array([3.0, 0, 0, 0, 0, 0]), 0.0)
    np.testing.assert_allclose(ev.A, [[1, 0, 0, 0, 0, 0]])
    assert ev.b[0] == pytest.approx(-0.5 * 1.0) and c.velocity_level == [True]


@pytest.mark.parametrize(
    "expression,message",
    [
        ("x**2 - yy", "constraint 'bad': unknown symbol\\(s\\) yy"),
        ("x**2 - (y", "constraint 'bad': cannot parse"),
        ("import os", "constraint 'bad': cannot parse"),
    ],
)
def test_bad_expressions_name_the_constraint(expression, message):
    with pytest.raises(ConstraintError, match=message):
        CompiledConstraints([Constraint("bad", expression)])


def test_the_kernel_printer_leaves_out_strict_where_sympy_lacks_it():
    # sympy before 1.13 (Ubuntu noble's python3-sympy, the Docker image's) has no 'strict'
    # setting and refuses it: "Unknown setting 'strict'".  A printer class without it stands in.
    import sympy as sp

    from ship_controller.constraints import _kernel_printer, make_printer

    modern = _kernel_printer()
    assert "strict" in modern._default_settings  # sympy 1.14, pinned: strict is used
    old_settings = {k: v for k, v in modern._default_settings.items() if k != "strict"}
    older = type("OlderPrinter", (modern,), {"_default_settings": old_settings})
    with pytest.raises(TypeError, match="strict"):
        older({"strict": True})
    x = sp.Symbol("x")
    assert make_printer(older).doprint(sp.sin(x) ** 2) == make_printer(modern).doprint(sp.sin(x) ** 2)
