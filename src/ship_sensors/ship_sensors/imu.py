"""An IMU: angular rate, specific force (gravity included) and orientation, in its own FLU frame.

    gyro  = omega_flu + b_g(t) + v_g        accel = f_flu + b_a(t) + v_a
    orientation = q_enu_flu (x) small rotation of white noise (an AHRS's output)

The IMU sits at the body origin, axes along the body's (FLU, REP-103/REP-145).  Specific
force is what an accelerometer senses, f = a - g: at rest, level, it reads +9.81 m/s^2 up.
The body acceleration a (over ground, NED treated as inertial) comes from the plant's
state: a_frd = dv/dt + omega x v, with dv/dt over the last plant step (backward difference:
the mean over the step, since the plant holds its forces over a step).

Defaults (one sigma; every one a parameter of the node): white noise as VRX's WAM-V IMU
(gyro 0.009 rad/s, accelerometer 0.021 m/s^2); bias instability as first-order Gauss-Markov,
gyro 0.0005 rad/s over 400 s and accelerometer 0.005 m/s^2 over 300 s (MEMS grade, of the
order of an Xsens MTi-300's 10 deg/h in-run gyro stability and 15 ug accelerometer
stability, widened: assumed); orientation noise roll/pitch 0.0035 rad (0.2 deg), yaw 0.0175
rad (1 deg), an MTi-300's dynamic roll/pitch and heading accuracy (Xsens MTi 100-series data sheet).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .frames import FRD_TO_FLU, GRAVITY, q_enu_flu, quaternion_multiply, quaternion_zyx, rotation
from .gauss_markov import GaussMarkov


@dataclass(frozen=True)
class ImuGrade:
    gyro_sigma: float = 0.009  # rad/s, white, per axis (VRX)
    accel_sigma: float = 0.021  # m/s^2, white, per axis (VRX)
    gyro_bias_sigma: float = 0.0005  # rad/s, Gauss-Markov (assumed, see above)
    gyro_bias_tau: float = 400.0  # s
    accel_bias_sigma: float = 0.005  # m/s^2, Gauss-Markov (assumed)
    accel_bias_tau: float = 300.0  # s
    roll_pitch_sigma: float = 0.0035  # rad, orientation output, white
    yaw_sigma: float = 0.0175  # rad


PRESETS = {
    "vrx": ImuGrade(),
    # a tactical-grade unit, ten times quieter (for the sweep's other end)
    "tactical": ImuGrade(0.0009, 0.0021, 0.00005, 400.0, 0.0005, 300.0, 0.00035, 0.00175),
}


def specific_force_frd(
    q_ned_frd: np.ndarray, nu: np.ndarray, nu_previous: np.ndarray | None, dt: float
) -> np.ndarray:
    """f = a - g in FRD: a = dv/dt + omega x v (v, omega the body's), g = [0, 0, g] in NED."""
    v, omega = nu[:3], nu[3:]
    dv = np.zeros(3) if nu_previous is None else (nu[:3] - nu_previous[:3]) / dt
    a = dv + np.cross(omega, v)
    return a - rotation(q_ned_frd).T @ np.array([0.0, 0.0, GRAVITY])


class ImuModel:
    def __init__(self, grade: ImuGrade, dt: float, rng: np.random.Generator) -> None:
        self.grade, self.dt, self.rng = grade, dt, rng
        self.gyro_bias = GaussMarkov(grade.gyro_bias_sigma, grade.gyro_bias_tau, dt, rng, size=3)
        self.accel_bias = GaussMarkov(grade.accel_bias_sigma, grade.accel_bias_tau, dt, rng, size=3)

    @property
    def orientation_sigma(self) -> np.ndarray:
        g = self.grade
        return np.array([g.roll_pitch_sigma, g.roll_pitch_sigma, g.yaw_sigma])

    def measure(
        self, q_ned_frd: np.ndarray, nu: np.ndarray, specific_force: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_enu_flu, angular rate FLU rad/s, specific force FLU m/s^2) of one sample; biases step."""
        g = self.grade
        omega = FRD_TO_FLU @ nu[3:] + self.gyro_bias.value + g.gyro_sigma * self.rng.standard_normal(3)
        force = (
            FRD_TO_FLU @ specific_force + self.accel_bias.value + g.accel_sigma * self.rng.standard_normal(3)
        )
        roll, pitch, yaw = self.orientation_sigma * self.rng.standard_normal(3)
        q = quaternion_multiply(q_enu_flu(q_ned_frd), quaternion_zyx(roll, pitch, yaw))
        self.gyro_bias.step()
        self.accel_bias.step()
        return q / np.linalg.norm(q), omega, force
