import numpy as np
import pytest

from ship_plant.kinematics import (
    Rzyx,
    euler_to_quaternion,
    quaternion_to_euler,
    quaternion_to_rotation,
)

rng = np.random.default_rng(1)
ANGLES = [(rng.uniform(-np.pi, np.pi), rng.uniform(-1.5, 1.5), rng.uniform(-np.pi, np.pi)) for _ in range(50)]


@pytest.mark.parametrize("phi,theta,psi", ANGLES)
def test_rzyx_is_a_rotation(phi, theta, psi):
    R = Rzyx(phi, theta, psi)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)


@pytest.mark.parametrize("phi,theta,psi", ANGLES)
def test_quaternion_euler_round_trip(phi, theta, psi):
    q = euler_to_quaternion(phi, theta, psi)
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(quaternion_to_euler(q), [phi, theta, psi], atol=1e-9)
    np.testing.assert_allclose(quaternion_to_rotation(q), Rzyx(phi, theta, psi), atol=1e-14)


def test_rzyx_rotates_body_x_axis_to_heading():
    np.testing.assert_allclose(Rzyx(0.0, 0.0, np.pi / 2) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)
