import dataclasses

import numpy as np
import pytest

from ship_plant.dynamics import (
    ShipModel,
    coriolis_rigid_body,
    coriolis_rigid_body_force,
    kinetic_energy,
    m2c,
    m2c_force,
    make_state,
)
from ship_plant.integration import integrate_reference, rk4_step, state_to_eta
from ship_plant.kinematics import eulerang
from ship_plant.vessel import load_vessel

VESSEL = load_vessel()
rng = np.random.default_rng(7)


def random_nu(scale=1.0):
    return rng.normal(0.0, scale, 6)


@pytest.mark.parametrize("seed", range(20))
def test_coriolis_is_skew_symmetric_and_equals_m2c(seed):
    nu = np.random.default_rng(seed).normal(0.0, 2.0, 6)
    C_RB = coriolis_rigid_body(VESSEL.mass, VESSEL.center_of_gravity, VESSEL.inertia_origin, nu)
    C_A = m2c(VESSEL.added_mass_matrix, nu)
    for C in (C_RB, C_A, C_RB + C_A):
        np.testing.assert_allclose(C, -C.T, atol=1e-9)
    np.testing.assert_allclose(C_RB @ nu, m2c(VESSEL.rigid_body_mass_matrix, nu) @ nu, rtol=1e-12, atol=1e-6)


@pytest.mark.parametrize("seed", range(20))
def test_cross_product_forms_equal_the_matrix_forms(seed):
    nu = np.random.default_rng(100 + seed).normal(0.0, 2.0, 6)
    C_RB = coriolis_rigid_body(VESSEL.mass, VESSEL.center_of_gravity, VESSEL.inertia_origin, nu)
    fast = coriolis_rigid_body_force(VESSEL.mass, VESSEL.center_of_gravity, VESSEL.inertia_origin, nu)
    np.testing.assert_allclose(fast, C_RB @ nu, rtol=1e-12, atol=1e-8)
    np.testing.assert_allclose(
        m2c_force(VESSEL.mass_matrix, nu), m2c(VESSEL.mass_matrix, nu) @ nu, rtol=1e-12, atol=1e-8
    )


def test_eta_dot_equals_j_nu_against_finite_differences():
    model = ShipModel(VESSEL)
    x = make_state([1.0, -2.0, 0.1, 0.2, -0.3, 1.0], [1.5, -0.4, 0.2, 0.05, -0.03, 0.08])
    tau = np.array([5e3, 1e3, 0.0, 0.0, 0.0, 2e3])
    h = 1e-4
    eta_plus = state_to_eta(rk4_step(model.state_derivative, x, tau, h))
    eta_minus = state_to_eta(rk4_step(model.state_derivative, x, tau, -h))
    eta_dot_fd = (eta_plus - eta_minus) / (2 * h)
    eta_dot = eulerang(state_to_eta(x)) @ x[7:]
    np.testing.assert_allclose(eta_dot_fd, eta_dot, rtol=1e-6, atol=1e-8)


def test_kinetic_energy_never_increases_without_force():
    vessel = dataclasses.replace(VESSEL, restoring_stiffness=np.zeros(3))  # no potential energy
    model = ShipModel(vessel)
    x = make_state([0, 0, 0, 0.1, 0.05, 0], [3.0, 1.0, 0.5, 0.2, 0.1, 0.3])
    energies = []
    for _ in range(2000):
        energies.append(kinetic_energy(model.M, x[7:]))
        x = rk4_step(model.state_derivative, x, np.zeros(6), 0.01)
    assert np.all(np.diff(energies) <= 1e-9 * energies[0])
    assert energies[-1] < 0.5 * energies[0]  # and the damping really dissipates


def test_constant_thrust_gives_the_terminal_surge_speed():
    model = ShipModel(VESSEL)
    force = 2.0e4  # N
    d1, q1 = VESSEL.linear_damping[0], VESSEL.quadratic_damping[0]
    u_expected = (-d1 + np.sqrt(d1**2 + 4 * q1 * force)) / (2 * q1)  # d1 u + q1 u|u| = F
    x = make_state(np.zeros(6), np.zeros(6))
    tau = np.array([force, 0, 0, 0, 0, 0])
    for _ in range(300):  # 300 s, about 30 surge time constants
        x = rk4_step(model.state_derivative, x, tau, 1.0, substeps=4)
    assert x[7] == pytest.approx(u_expected, rel=1e-6)
    assert abs(x[8]) < 1e-9 and abs(x[12]) < 1e-9


def test_heave_natural_period():
    linear = VESSEL.linear_damping.copy()
    linear[2] = 0.0
    quadratic = VESSEL.quadratic_damping.copy()
    quadratic[2] = 0.0
    model = ShipModel(dataclasses.replace(VESSEL, linear_damping=linear, quadratic_damping=quadratic))
    m33 = VESSEL.mass_matrix[2, 2]
    expected = (
        2 * np.pi * np.sqrt(m33 / (VESSEL["rho_water"] * VESSEL["gravity"] * VESSEL["waterplane_area"]))
    )
    dt = 0.001
    x = make_state([0, 0, 0.01, 0, 0, 0], np.zeros(6))
    z = []
    for _ in range(int(5 * expected / dt)):
        z.append(x[2])
        x = rk4_step(model.state_derivative, x, np.zeros(6), dt)
    z = np.array(z)
    up = np.nonzero((z[:-1] < 0) & (z[1:] >= 0))[0]
    crossings = up + (-z[up]) / (z[up + 1] - z[up])  # linear interpolation, in steps
    measured = np.mean(np.diff(crossings)) * dt
    assert measured == pytest.approx(expected, rel=0.02)


def test_rk4_converges_at_fourth_order():
    # nu|nu| has a discontinuous second derivative where a velocity changes sign, which
    # caps any fixed-step method below fourth order there: test on the smooth part.
    model = ShipModel(dataclasses.replace(VESSEL, quadratic_damping=np.zeros(6)))
    x0 = make_state([0, 0, 0.2, 0.3, 0.1, 0.5], [2.0, 0.5, -0.3, 0.2, -0.1, 0.3])
    tau = np.array([1e4, 3e3, 0, 0, 0, 5e3])
    duration = 2.0
    reference = integrate_reference(model.state_derivative, x0, tau, duration)

    def error(dt):
        x = x0.copy()
        for _ in range(round(duration / dt)):
            x = rk4_step(model.state_derivative, x, tau, dt)
        return np.linalg.norm(x - reference)

    errors = [error(dt) for dt in (0.04, 0.02, 0.01)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(12.0 < r < 20.0 for r in ratios), (errors, ratios)


def test_uncertain_model_scales_mass_and_forces():
    nominal = ShipModel(VESSEL)
    actual = ShipModel(VESSEL, mass_uncertainty=0.2, force_uncertainty=0.3)
    x = make_state([0, 0, 0.1, 0.1, 0, 0], random_nu())
    R = np.eye(3)
    Q = nominal.model_forces(x[:3], R, x[7:])
    tau = random_nu(1e3)
    np.testing.assert_allclose(
        actual.acceleration(x[:3], R, x[7:], tau),
        np.linalg.solve(1.2 * VESSEL.mass_matrix, 1.3 * Q + tau),
        rtol=1e-12,
    )


def test_current_acts_through_relative_velocity():
    current = np.array([0.5, 0.0, 0.0])
    model = ShipModel(VESSEL, current_ned=current)
    x = make_state(np.zeros(6), [0.5, 0, 0, 0, 0, 0])  # drifting with the current
    np.testing.assert_allclose(model.state_derivative(x, np.zeros(6))[7:], 0.0, atol=1e-12)
