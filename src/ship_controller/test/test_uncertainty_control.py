"""The switching law: its implicit solve, and the paper's gain condition."""

import numpy as np
import pytest

from ship_controller.uncertainty_control import (
    SWITCHING_FUNCTIONS,
    CompensationGains,
    UncertaintyCompensator,
    implicit_switching_argument,
    switching,
)

GAINS = CompensationGains()


@pytest.mark.parametrize("kind", SWITCHING_FUNCTIONS)
@pytest.mark.parametrize("dt", [1e-3, 1e-2, 0.1])
def test_implicit_argument_solves_backward_euler(kind, dt):
    s = np.r_[np.linspace(-1, 1, 41), np.logspace(-9, 1, 21), -np.logspace(-9, 1, 21)]
    c, eps = GAINS.switching_gain, GAINS.epsilon
    x = implicit_switching_argument(kind, s, dt, c, eps)
    np.testing.assert_allclose(x + dt * switching(kind, x, c, eps), s, rtol=1e-9, atol=1e-15)
    assert np.all(np.sign(x) == np.sign(s))  # never overshoots zero
    assert np.all(np.abs(x) <= np.abs(s))


def test_paper_gains():
    assert GAINS.switching_gain == pytest.approx(6 * 2 * 10.035 / 0.01)
    # deltaM = 0.2 M: n sigma ||Mbar|| = 6 * 0.2 / 1.2 = 1, so the margin is -alpha0
    assert GAINS.gain_condition_margin(0.2) == pytest.approx(-0.01)


def test_first_step_starts_the_estimator_at_the_measurement():
    comp = UncertaintyCompensator(np.eye(6) * 2.0)
    Qu, s = comp.step(np.ones(6), 0.0, np.zeros(6))
    np.testing.assert_array_equal(Qu, 0.0)
    np.testing.assert_array_equal(s, 0.0)
    Qu, s = comp.step(np.ones(6) * 1.001, 0.01, np.zeros(6))  # the ship accelerated, the nominal did not
    assert np.all(Qu < 0)  # pushes back towards the nominal


def test_bad_choices_are_named():
    with pytest.raises(ValueError, match="switching_function"):
        UncertaintyCompensator(np.eye(6), switching_function="sign")
    with pytest.raises(ValueError, match="discretisation"):
        UncertaintyCompensator(np.eye(6), discretisation="magic")
