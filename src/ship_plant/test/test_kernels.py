"""The compiled batch kernels: equal to the numpy formulas they replaced, and batch = N single calls.

reference_numbers.json holds inputs and outputs of the old numpy code (bench/baseline_numpy.py of
commit 23f00bd, read by bench/from_history.py), written by bench/make_reference_numbers.py
before the kernels replaced it.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from ship_plant.dynamics import (
    PARAMETER_SIZE,
    ShipModel,
    batch_acceleration,
    batch_model_forces,
    batch_state_derivative,
    pack_parameters,
)
from ship_plant.integration import batch_rk4_step, rk4_step, state_to_eta
from ship_plant.kinematics import (
    Rzyx,
    euler_to_quaternion,
    eulerang,
    quaternion_rate,
    quaternion_to_euler,
    quaternion_to_rotation,
)
from ship_plant.vessel import load_vessel

VESSEL = load_vessel()
REFERENCE = json.loads((Path(__file__).parent / "reference_numbers.json").read_text())
MODELS = {name: ShipModel(VESSEL, **kwargs) for name, kwargs in REFERENCE["models"].items()}
CASES = REFERENCE["cases"]
RTOL = 1e-12


def close(actual, expected, scale=None):
    """Relative to 1e-12 of the largest magnitude of the expected vector (zeros compare absolutely)."""
    expected = np.asarray(expected)
    scale = np.abs(expected).max() if scale is None else scale
    np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=RTOL * scale)


@pytest.mark.parametrize("case", CASES, ids=lambda c: c["model"])
def test_one_ship_equals_the_numpy_reference(case):
    model, x, tau = MODELS[case["model"]], np.array(case["x"]), np.array(case["tau"])
    R = quaternion_to_rotation(x[3:7])
    close(R, case["rotation"])
    close(state_to_eta(x), case["eta"])
    close(model.model_forces(x[:3], R, x[7:]), case["model_forces"])
    close(model.state_derivative(x, tau), case["state_derivative"])
    close(rk4_step(model.state_derivative, x, tau, 0.01), case["rk4_step"])
    close(rk4_step(model.state_derivative, x, tau, 0.05, 3), case["rk4_step_3_substeps"])


def test_euler_to_quaternion_equals_the_numpy_reference():
    for angles, q in REFERENCE["euler_to_quaternion"]:
        close(euler_to_quaternion(*angles), q)


def batch_inputs():
    x = np.array([c["x"] for c in CASES])
    tau = np.array([c["tau"] for c in CASES])
    params = np.vstack([MODELS[c["model"]].params for c in CASES])
    return x, tau, params


def test_batch_with_a_model_per_ship_equals_the_references_and_single_calls():
    x, tau, params = batch_inputs()
    assert params.shape == (len(CASES), PARAMETER_SIZE)
    R = quaternion_to_rotation(x[:, 3:7])
    forces = batch_model_forces(params, x[:, :3], R, x[:, 7:])
    derivative = batch_state_derivative(params, x, tau)
    stepped = batch_rk4_step(params, x, tau, 0.05, 3)
    for i, case in enumerate(CASES):
        close(forces[i], case["model_forces"])
        close(derivative[i], case["state_derivative"])
        close(stepped[i], case["rk4_step_3_substeps"])
        model = MODELS[case["model"]]
        # one ship through the wrappers: the same arithmetic, bit for bit
        np.testing.assert_array_equal(derivative[i], model.state_derivative(x[i], tau[i]))
        np.testing.assert_array_equal(stepped[i], rk4_step(model.state_derivative, x[i], tau[i], 0.05, 3))
        np.testing.assert_array_equal(forces[i], model.model_forces(x[i, :3], R[i], x[i, 7:]))


def test_one_parameter_row_serves_every_ship():
    x, tau, _ = batch_inputs()
    model = MODELS["uncertain_current"]
    stepped = batch_rk4_step(model.params, x, tau, 0.01, 1)
    R = quaternion_to_rotation(x[:, 3:7])
    acceleration = batch_acceleration(model.params, x[:, :3], R, x[:, 7:], tau)
    for i in range(len(x)):
        np.testing.assert_array_equal(stepped[i], rk4_step(model.state_derivative, x[i], tau[i], 0.01))
        np.testing.assert_array_equal(acceleration[i], model.acceleration(x[i, :3], R[i], x[i, 7:], tau[i]))


def test_pack_parameters_is_what_the_model_holds():
    kwargs = dict(mass_uncertainty=0.2, force_uncertainty=0.3, current_ned=np.array([0.1, 0.2, 0.0]))
    np.testing.assert_array_equal(pack_parameters(VESSEL, **kwargs), ShipModel(VESSEL, **kwargs).params[0])


def test_kinematics_batches_equal_single_calls():
    rng = np.random.default_rng(3)
    angles = rng.uniform(-1.4, 1.4, (7, 3))
    q = euler_to_quaternion(angles[:, 0], angles[:, 1], angles[:, 2])
    assert q.shape == (7, 4)
    omega = rng.normal(size=(7, 3))
    eta = np.column_stack([rng.normal(size=(7, 3)), angles])
    for i in range(7):
        np.testing.assert_array_equal(q[i], euler_to_quaternion(*angles[i]))
        np.testing.assert_array_equal(quaternion_to_rotation(q)[i], quaternion_to_rotation(q[i]))
        np.testing.assert_array_equal(quaternion_to_euler(q)[i], quaternion_to_euler(q[i]))
        np.testing.assert_array_equal(quaternion_rate(q, omega)[i], quaternion_rate(q[i], omega[i]))
        np.testing.assert_array_equal(Rzyx(*angles.T)[i], Rzyx(*angles[i]))
        np.testing.assert_array_equal(eulerang(eta)[i], eulerang(eta[i]))


def test_rk4_step_wants_a_ship_model():
    with pytest.raises(TypeError, match="state_derivative"):
        rk4_step(lambda x, tau: x, np.zeros(13), np.zeros(6), 0.01)
