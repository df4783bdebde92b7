"""The estimator against a known motion, without rclpy: accuracy, consistency (NEES), late measurements."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from ship_sensors.compass import DEFAULT_SIGMA
from ship_sensors.estimator import (
    P_,
    DelayedFusion,
    Ekf,
    heading_event,
    imu_event,
    initial_position_error,
    initial_state,
    noise_model,
    rzyx,
    tzyx,
)
from ship_sensors.frames import euler_zyx, quaternion_zyx, rotation
from ship_sensors.gnss import PRESETS as GNSS
from ship_sensors.imu import PRESETS as IMU
from ship_sensors.suite import SensorSuite, Timing

DT = 0.01


# A synthetic ship motion: surging, swaying, turning and rolling, kinematically exact (Euler angles and
# body velocities smooth in t, body rates from Theta_dot = T(Theta) omega, position by the trapezoid).
def theta(t: float) -> tuple[np.ndarray, np.ndarray]:
    th = np.array(
        [0.03 * math.sin(1.5 * t), 0.01 * math.sin(0.7 * t), 0.5 + 0.02 * t + 0.2 * math.sin(0.1 * t)]
    )
    dth = np.array([0.045 * math.cos(1.5 * t), 0.007 * math.cos(0.7 * t), 0.02 + 0.02 * math.cos(0.1 * t)])
    return th, dth


def body_velocity(t: float) -> np.ndarray:
    return np.array([1.0 + 0.1 * math.sin(0.3 * t), 0.05 * math.cos(0.5 * t), 0.0])


def trajectory(duration: float, dt: float) -> np.ndarray:
    """(steps + 1, 13) plant states [p NED, q, nu] at t = k dt."""
    n = round(duration / dt)
    out = np.zeros((n + 1, 13))
    p = np.array([3.0, 9.0, 0.0])
    previous = None
    for k in range(n + 1):
        t = k * dt
        th, dth = theta(t)
        omega = np.linalg.solve(tzyx(th), dth)
        v = body_velocity(t)
        v_ned = rzyx(th) @ v
        if previous is not None:
            p = p + 0.5 * dt * (previous + v_ned)
        previous = v_ned
        out[k] = np.concatenate([p, quaternion_zyx(*th), v, omega])
    return out


def run(
    preset: str,
    seed: int,
    duration: float,
    gnss_latency: int = 0,
    imu_latency: int = 0,
    sample_every: int = 100,
):
    """The filter over a run of the suite on the synthetic truth: (times, position errors, covariances)."""
    truth = trajectory(duration, DT)
    grade, imu = GNSS[preset], IMU["vrx"]
    suite = SensorSuite(
        DT,
        seed,
        (grade, Timing(20, gnss_latency)),
        (imu, Timing(1, imu_latency)),
        (DEFAULT_SIGMA, Timing(10, 0)),
    )
    noise = noise_model(grade, imu, DEFAULT_SIGMA, DT)
    x0 = truth[0]
    pose0 = np.concatenate([x0[:3], euler_zyx(x0[3:7])])
    sigma_p = float(math.hypot(grade.horizontal_sigma, grade.vertical_sigma))
    start = initial_state(pose0, rotation(x0[3:7]) @ x0[7:10], (sigma_p, 0.1, 0.05), noise)
    fusion = DelayedFusion(Ekf(noise), start)
    errors, covariances, times = [], [], []
    for k, x in enumerate(truth):
        for stream, taken, value in suite.step(k, x):
            t_ns = round(taken * DT * 1e9)
            if stream == "imu":
                fusion.add("imu", t_ns, imu_event(*value))
            elif stream == "heading":
                fusion.add("heading", t_ns, heading_event(value))
            else:
                fusion.add(stream, t_ns, value)
        if k % sample_every == 0 and k > 0:
            s = fusion.estimate(round(k * DT * 1e9))
            errors.append(s.x[P_] - x[:3])
            covariances.append(s.P[P_, P_])
            times.append(k * DT)
    return np.array(times), np.array(errors), np.array(covariances), fusion


def nees(errors, covariances) -> np.ndarray:
    return np.array([e @ np.linalg.solve(P, e) for e, P in zip(errors, covariances, strict=True)])


@pytest.mark.parametrize("preset", ["rtk", "sbas"])
def test_position_error_at_or_below_the_gnss_sigma(preset):
    _, errors, _, _ = run(preset, seed=1, duration=60.0, sample_every=10)
    horizontal = np.sqrt(np.mean(errors[:, :2] ** 2))
    assert horizontal <= GNSS[preset].horizontal_sigma, (preset, horizontal, GNSS[preset].horizontal_sigma)


@pytest.mark.parametrize("preset", ["rtk", "sbas"])
def test_nees_in_the_95_percent_chi2_band(preset):
    """Mean position NEES over seeds x samples (5 s apart) in the two-sided 95 % band of chi^2(3 M) / M."""
    values = []
    for seed in range(6):
        _, errors, covariances, _ = run(preset, seed=seed, duration=20.0, sample_every=500)
        values.extend(nees(errors, covariances))
    m = len(values)
    low, high = chi2.ppf(0.025, 3 * m) / m, chi2.ppf(0.975, 3 * m) / m
    assert low <= np.mean(values) <= high, (preset, np.mean(values), low, high)


def test_delayed_gnss_is_fused_at_its_stamp():
    """GNSS 0.2 s late: the estimate still meets the sigma; the late fixes were replayed into the history."""
    _, errors, _, fusion = run("rtk", seed=2, duration=30.0, gnss_latency=20, sample_every=10)
    assert fusion.replayed > 0
    assert np.sqrt(np.mean(errors[:, :2] ** 2)) <= GNSS["rtk"].horizontal_sigma


def test_replay_equals_the_filter_given_the_events_in_order():
    """The same events, one late: the history's replay gives the state of the filter fed in stamp order."""
    noise = noise_model(GNSS["rtk"], IMU["vrx"], DEFAULT_SIGMA, DT)
    start = initial_state(np.zeros(6), np.zeros(3), (1.0, 0.1, 0.05), noise)
    f = np.array([0.1, 0.0, -9.80665])
    imu = [(round(k * DT * 1e9), (np.zeros(3), f, np.zeros(3))) for k in range(30)]
    fix = (round(10 * DT * 1e9), np.array([0.5, -0.2, 0.0]))
    in_order = DelayedFusion(Ekf(noise), start)
    late = DelayedFusion(Ekf(noise), start)
    for t, z in imu:
        in_order.add("imu", t, z)
        if t == fix[0]:
            in_order.add("fix", *fix)
        late.add("imu", t, z)
    late.add("fix", *fix)  # 20 samples after its stamp
    a, b = in_order.estimate(imu[-1][0]), late.estimate(imu[-1][0])
    assert np.allclose(a.x, b.x, atol=1e-12) and np.allclose(a.P, b.P, atol=1e-12)
    assert late.replayed == 19


def test_the_compiled_filter_is_the_numpy_filter():
    noise = noise_model(GNSS["sbas"], IMU["vrx"], DEFAULT_SIGMA, DT)
    states = []
    for compiled in (False, True):
        s = initial_state(
            np.array([1.0, 2.0, 0.0, 0.05, 0.02, 0.5]), np.array([1.0, 0.0, 0.0]), (1.0, 0.1, 0.05), noise
        )
        ekf = Ekf(noise, compiled)
        for k in range(1, 200):
            ekf.predict(s, k * 10_000_000, (np.array([0.01, -0.02, 0.03]), np.array([0.1, 0.05, -9.8])))
            ekf.update(s, "orientation", np.array([0.06, 0.01, 0.52 + 0.001 * k]))
            if k % 20 == 0:
                ekf.update(s, "fix", np.array([1.0 + 0.01 * k, 2.0, 0.0]))
                ekf.update(s, "vel", np.array([1.0, 0.1, 0.0]))
            if k % 10 == 0:
                ekf.update(s, "heading", np.array([0.5]))
        ekf.predict(s, 205 * 10_000_000)  # the last sample held
        states.append(s)
    assert np.allclose(states[0].x, states[1].x, rtol=0, atol=1e-12)
    assert np.allclose(states[0].P, states[1].P, rtol=0, atol=1e-12)


def test_an_unknown_start_is_drawn_from_the_seed_horizontal_and_none_at_zero():
    a, b, c = (initial_position_error(s, 2.0) for s in (7, 7, 8))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a[2] == 0.0 and np.all(a[:2] != 0.0)  # north and east only
    assert np.array_equal(initial_position_error(7, 0.0), np.zeros(3))
    draws = np.array([initial_position_error(s, 2.0)[:2] for s in range(2000)])
    assert abs(draws.std() - 2.0) < 0.1 and abs(draws.mean()) < 0.1
