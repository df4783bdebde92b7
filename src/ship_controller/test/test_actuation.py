"""ship_controller.actuation without ROS: what is allocated is what the actuators deliver."""

from __future__ import annotations

import numpy as np
import pytest

from ship_controller.actuation import Actuation, lag_inverse, reachable
from ship_plant.actuators import load_actuator_set
from ship_plant.dynamics import ShipModel
from ship_plant.vessel import load_vessel

ACTUATORS = load_actuator_set()
RHO = 1000.0
DT = 0.01


@pytest.fixture(scope="module")
def M_inv():  # noqa: N802 (the formula's name)
    return np.linalg.inv(ShipModel(load_vessel()).M)


def test_reachable_values_are_delivered_by_their_lag_inverse():
    rng = np.random.default_rng(1)
    for _ in range(200):
        delivered = rng.uniform(ACTUATORS.lower, ACTUATORS.upper)
        low, high = reachable(ACTUATORS, delivered, DT)
        assert np.all(low <= delivered + 1e-12) and np.all(delivered <= high + 1e-12)
        target = rng.uniform(low, high)
        response = ACTUATORS.respond(delivered, lag_inverse(ACTUATORS, delivered, target, DT), DT)
        np.testing.assert_allclose(response, target, rtol=1e-9, atol=1e-9)
        # the ends are the farthest a command can take each channel in one step
        full = ACTUATORS.respond(delivered, ACTUATORS.upper, DT)
        np.testing.assert_allclose(full, high, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("mode", ["generalised", "constraints"])
def test_the_allocated_force_is_the_delivered_force(M_inv, mode):
    """Sailing at 2 m/s: the plant's actuator model, fed the commands, delivers what the
    controller expects, and that is B f of the allocation (to rounding: a rudder's lift is
    thrust x angle, which Actuation.step's second solve makes exact)."""
    actuation = Actuation(ACTUATORS, mode, M_inv, RHO, DT)
    nu = np.array([2.0, 0.1, 0.0, 0.0, 0.0, 0.02])
    A = np.array([[0, 0, 0, 1.0, 0, 0], [0, 1.0, 0, 0, 0, 8.0]])  # roll and a sway/yaw row
    delivered = ACTUATORS.initial()
    rng = np.random.default_rng(2)
    saturated = 0
    for k in range(300):
        tau = np.array([800.0, 300.0, 0.0, 200.0, 0.0, 2000.0]) * (1 + 0.3 * rng.standard_normal(6))
        step = actuation.step(tau, nu, A)
        delivered = ACTUATORS.respond(delivered, step.commands, DT)
        np.testing.assert_allclose(actuation.delivered, delivered, rtol=0, atol=0)
        wrench = ACTUATORS.generalised_force(delivered, nu, RHO)
        np.testing.assert_array_equal(wrench, step.expected)
        B, _, _ = ACTUATORS.force_matrix(nu, RHO)
        allocated = B @ step.allocation.f
        assert np.abs(wrench - allocated).max() <= 1e-9 * np.abs(tau).max(), k
        saturated += step.allocation.n_saturated > 0
    assert saturated > 0  # the demands reach some bound: the case where it matters


def test_the_constraints_mode_reports_what_no_actuator_can_do(M_inv):
    """A heave constraint on a ship whose only vertical forces are two small fins, at rest:
    the residual is the whole demand, and nothing is commanded for it."""
    actuation = Actuation(ACTUATORS, "constraints", M_inv, RHO, DT)
    A = np.array([[0, 0, 1.0, 0, 0, 0]])
    tau = np.array([0, 0, 5e4, 0, 0, 0.0])
    step = actuation.step(tau, np.zeros(6), A)
    demand = A @ M_inv @ tau
    np.testing.assert_allclose(step.allocation.residual, -demand, rtol=1e-9)
    assert not step.allocation.exact


def test_a_bad_mode_is_refused_by_name(M_inv):
    with pytest.raises(ValueError, match="actuation mode"):
        Actuation(ACTUATORS, "ideal", M_inv, RHO, DT)


@pytest.mark.parametrize("conditioned", [False, True])
def test_q_u_does_not_wind_up_when_conditioned_on_what_is_applied(conditioned):
    """The nominal ship, a controller asking a constant Q^c, actuators that give half of
    every demand: without conditioning e and Q^u grow (nothing is unknown: the model is
    exact); conditioned on the applied force, Q^u stays near zero."""
    from ship_controller.uncertainty_control import UncertaintyCompensator
    from ship_plant.dynamics import make_state

    model = ShipModel(load_vessel())
    compensator = UncertaintyCompensator(model.M)
    x = make_state(np.zeros(6), [1.0, 0, 0, 0, 0, 0])
    Qc = np.array([2000.0, 500.0, 0.0, 1000.0, 0.0, 3000.0])
    worst = 0.0
    for _ in range(300):
        nominal = model.state_derivative(x, Qc)[7:]
        Qu, _ = compensator.step(x[7:], DT, nominal)
        applied = 0.5 * (Qc + Qu)
        if conditioned:
            compensator.condition_on_applied(applied - (Qc + Qu))
        x = x + DT * model.state_derivative(x, applied)  # Euler, as nu_hat is integrated
        worst = max(worst, float(np.abs(Qu).max()))
    if conditioned:
        assert worst < 1.0  # N: nothing unknown, nothing compensated
    else:
        assert worst > 1e3  # measured 4.0e3 N after 3 s, and growing: the wind-up conditioning removes
