"""The sensor models' statistics, without rclpy: what each stream's configuration promises, it delivers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ship_sensors.compass import CompassModel
from ship_sensors.frames import (
    FRD_TO_FLU,
    GRAVITY,
    NED_TO_ENU,
    euler_zyx,
    q_enu_flu,
    q_ned_frd,
    quaternion_zyx,
    rotation,
    wrap,
    yaw_enu_from_ned,
)
from ship_sensors.gauss_markov import GaussMarkov
from ship_sensors.geodesy import Datum
from ship_sensors.gnss import PRESETS as GNSS
from ship_sensors.gnss import GnssGrade, GnssModel
from ship_sensors.imu import PRESETS as IMU
from ship_sensors.imu import ImuGrade, ImuModel, specific_force_frd
from ship_sensors.schedule import Schedule, period_steps
from ship_sensors.streams import sensor_generators


def within(sample_sd: float, sigma: float, tol: float = 0.10) -> bool:
    return abs(sample_sd / sigma - 1.0) <= tol


def test_gauss_markov_variance_and_correlation_are_the_process_s():
    """Stationary variance sigma^2 and lag-n autocorrelation exp(-n dt / tau), over an ensemble."""
    sigma, tau, dt, n = 0.3, 2.0, 0.1, 4000
    rng = np.random.default_rng(7)
    gm = GaussMarkov(sigma, tau, dt, rng, size=n)  # n independent biases
    start = gm.value.copy()
    for _ in range(10):
        gm.step()
    lag10 = gm.value.copy()
    assert within(start.std(), sigma, 0.05) and within(lag10.std(), sigma, 0.05)
    rho = np.corrcoef(start, lag10)[0, 1]
    assert abs(rho - math.exp(-10 * dt / tau)) < 0.04  # 0.607; sd of the estimate ~0.01


def test_gauss_markov_exact_whatever_the_step():
    """The exact discretisation: the same variance after 1 s whether stepped at 100 Hz or 1 Hz."""
    for dt in (0.01, 1.0):
        gm = GaussMarkov(1.0, 5.0, dt, np.random.default_rng(1), size=20000)
        x0 = gm.value.copy()
        for _ in range(round(1.0 / dt)):
            gm.step()
        assert abs(np.mean(x0 * gm.value) - math.exp(-1.0 / 5.0)) < 0.03
        assert within(gm.value.std(), 1.0, 0.03)


@pytest.mark.parametrize("preset", sorted(GNSS))
def test_gnss_white_noise_sd_within_10_percent_over_60_s(preset):
    grade = GNSS[preset]
    rate, duration = 5.0, 60.0
    white = GnssGrade(
        grade.horizontal_sigma, grade.vertical_sigma, grade.velocity_sigma, 0.0, 1.0, grade.status
    )
    model = GnssModel(white, 1 / rate, sensor_generators(3, "gnss")[0])
    errors = np.array([model.measure(np.zeros(3), np.zeros(3)) for _ in range(int(rate * duration))])
    pos, vel = errors[:, 0], errors[:, 1]
    for axis, sigma in enumerate((grade.horizontal_sigma, grade.horizontal_sigma, grade.vertical_sigma)):
        assert within(pos[:, axis].std(ddof=1), sigma), (preset, axis, pos[:, axis].std(ddof=1), sigma)
        assert within(vel[:, axis].std(ddof=1), grade.velocity_sigma)


def test_gnss_bias_is_the_gauss_markov_part_and_the_covariance_is_the_total():
    grade = GNSS["sbas"]
    n = 3000
    models = [GnssModel(grade, 0.2, np.random.default_rng(i)) for i in range(n)]
    biases = np.array([m.bias.value for m in models])
    assert within(biases[:, 0].std(), grade.bias_sigma[0], 0.05)
    total = np.array([m.measure(np.zeros(3), np.zeros(3))[0] for m in models])
    assert np.allclose(
        models[0].position_variance, [grade.horizontal_sigma**2] * 2 + [grade.vertical_sigma**2]
    )
    assert within(total[:, 2].std(), grade.vertical_sigma, 0.05)


def test_gnss_presets_from_their_cep():
    assert math.isclose(GNSS["rtk"].horizontal_sigma * 1.1774, 0.01, rel_tol=1e-3)
    assert math.isclose(GNSS["sbas"].horizontal_sigma * 1.1774, 1.0, rel_tol=1e-3)
    assert GNSS["rtk"].status == "gbas_fix" and GNSS["sbas"].status == "sbas_fix"


def test_imu_noise_sd_within_10_percent_over_60_s_at_100_hz():
    grade = IMU["vrx"]
    assert (grade.gyro_sigma, grade.accel_sigma) == (0.009, 0.021)  # VRX's
    quiet = ImuGrade(grade.gyro_sigma, grade.accel_sigma, 0.0, 1.0, 0.0, 1.0, 0.0035, 0.0175)
    model = ImuModel(quiet, 0.01, sensor_generators(5, "imu")[0])
    q = quaternion_zyx(0.0, 0.0, 0.3)
    nu = np.zeros(6)
    f = specific_force_frd(q, nu, nu, 0.01)
    samples = [model.measure(q, nu, f) for _ in range(6000)]
    gyro = np.array([s[1] for s in samples])
    accel = np.array([s[2] for s in samples])
    assert all(within(gyro[:, i].std(ddof=1), grade.gyro_sigma) for i in range(3))
    assert all(within(accel[:, i].std(ddof=1), grade.accel_sigma) for i in range(3))
    assert abs(accel[:, 2].mean() - GRAVITY) < 0.002  # at rest, level: +g up (REP-145)
    yaw_error = [wrap(euler_zyx(s[0])[2] - yaw_enu_from_ned(0.3)) for s in samples]
    assert within(float(np.std(yaw_error, ddof=1)), grade.yaw_sigma)


def test_imu_bias_instability_as_configured():
    grade = ImuGrade(0.0, 0.0, 0.002, 100.0, 0.01, 50.0, 0.0, 0.0)
    models = [ImuModel(grade, 0.01, np.random.default_rng(i)) for i in range(2000)]
    q, nu = quaternion_zyx(0, 0, 0), np.zeros(6)
    f = specific_force_frd(q, nu, None, 0.01)
    out = np.array([m.measure(q, nu, f)[1] for m in models])
    assert within(out[:, 0].std(), 0.002, 0.06)


def test_specific_force_of_a_turning_ship():
    """Steady turn: u = 2 m/s, r = 0.1 rad/s -> centripetal 0.2 m/s^2 to starboard (FRD +y)."""
    q = quaternion_zyx(0.0, 0.0, 1.0)
    nu = np.array([2.0, 0.0, 0.0, 0.0, 0.0, 0.1])
    f = specific_force_frd(q, nu, nu, 0.01)
    assert np.allclose(f, [0.0, 0.2, -GRAVITY])


def test_frames_round_trip_and_conventions():
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = quaternion_zyx(*rng.uniform(-1, 1, 3))
        back = q_ned_frd(q_enu_flu(q))
        assert np.allclose(back, q if q[0] >= 0 else -q)
        # the same physical rotation: R_enu_flu = NED_TO_ENU R_ned_frd FRD_TO_FLU
        assert np.allclose(rotation(q_enu_flu(q)), NED_TO_ENU @ rotation(q) @ FRD_TO_FLU)
    # heading north (yaw_ned 0) is REP-103 yaw +pi/2; heading east is 0
    assert math.isclose(euler_zyx(q_enu_flu(quaternion_zyx(0, 0, 0)))[2], math.pi / 2)
    assert abs(euler_zyx(q_enu_flu(quaternion_zyx(0, 0, math.pi / 2)))[2]) < 1e-12


def test_compass_noise_and_convention():
    model = CompassModel(0.0087, sensor_generators(9, "compass")[0])
    q = quaternion_zyx(0.0, 0.0, math.radians(30.0))
    errors = [wrap(model.measure(q) - math.radians(60.0)) for _ in range(600)]  # 10 Hz, 60 s
    assert within(float(np.std(errors, ddof=1)), 0.0087)


def test_geodesy_round_trip_about_the_datum():
    datum = Datum(13.7563, 100.4932, 0.0)
    lat, lon, h = datum.to_geodetic(np.array([111.0, -50.0, 2.0]))
    assert lat > datum.latitude and lon < datum.longitude and h < 0
    assert np.allclose(datum.to_ned(lat, lon, h), [111.0, -50.0, 2.0], atol=1e-6)
    assert math.isclose((lat - datum.latitude) * 110_700, 111.0, rel_tol=0.01)  # ~110.7 km per degree there


def test_schedule_rate_latency_jitter_exact():
    assert period_steps(10.0, 0.01, "gnss.rate") == 10
    with pytest.raises(ValueError, match="parameter 'gnss.rate'"):
        period_steps(3.0, 0.01, "gnss.rate")
    s = Schedule(period=10, latency=7)
    steps = [k for k in range(100) if s.measures(k)]
    assert steps == list(range(0, 100, 10))
    assert [s.delivery(k) - k for k in steps] == [7] * 10
    jittered = Schedule(period=1, latency=2, jitter=3, rng=np.random.default_rng(4))
    delivered = [jittered.delivery(k) for k in range(1000)]
    assert all(b >= a for a, b in zip(delivered, delivered[1:], strict=False))  # in order
    assert (
        min(d - k for k, d in enumerate(delivered)) == 2 and max(d - k for k, d in enumerate(delivered)) == 5
    )


def test_streams_one_per_sensor_and_reproducible():
    a, b = (
        sensor_generators(1, "gnss")[0].standard_normal(5),
        sensor_generators(1, "gnss")[0].standard_normal(5),
    )
    assert np.array_equal(a, b)
    assert not np.array_equal(a, sensor_generators(1, "imu")[0].standard_normal(5))
    assert not np.array_equal(a, sensor_generators(2, "gnss")[0].standard_normal(5))
    assert not np.array_equal(a, sensor_generators(1, "gnss")[1].standard_normal(5))  # timing: its own
