"""The compiled batch kernels: equal to the numpy formulas they replaced, and batch = N single calls.

reference_numbers.json holds inputs and outputs of the old numpy code (bench/baseline_numpy.py of
commit 23f00bd, read by bench/from_history.py), written by bench/make_reference_numbers.py
before the kernels replaced it.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from ship_disturbance.loads import EnvironmentConditions, EnvironmentLoads
from ship_disturbance.morison import (
    HullStrips,
    batch_morison_components,
    batch_morison_load,
    equally_spaced_runs,
    morison_components,
    morison_load,
)
from ship_disturbance.waves import SEA_COLUMNS, WaveField, stack_seas
from ship_disturbance.wind import Windage, batch_wind_load, blendermann_coefficients, relative_wind, wind_load
from ship_plant.dynamics import make_state
from ship_plant.kinematics import quaternion_to_rotation
from ship_plant.vessel import load_vessel

VESSEL = load_vessel()
STRIPS = HullStrips.from_vessel(VESSEL)
WINDAGE = Windage.from_vessel(VESSEL)
REFERENCE = json.loads((Path(__file__).parent / "reference_numbers.json").read_text())
FIELDS = ("amplitude", "omega", "k", "direction", "phase")
SEAS = {
    name: WaveField(*(np.array(sea[f]) for f in FIELDS), sea["depth"])
    for name, sea in REFERENCE["seas"].items()
}
RTOL = 1e-12


def close(actual, expected):
    """Relative to 1e-12 of the largest magnitude of the expected array."""
    expected = np.asarray(expected)
    np.testing.assert_allclose(actual, expected, rtol=RTOL, atol=RTOL * np.abs(expected).max())


def test_the_hulls_are_two_runs_of_equally_spaced_strips():
    n = int(VESSEL["strips_per_hull"])
    np.testing.assert_array_equal(STRIPS.runs, [[0, n], [n, n]])
    points = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [5, 5, 5], [6, 6, 6], [7, 7, 7.0]])
    np.testing.assert_array_equal(equally_spaced_runs(points), [[0, 3], [3, 2], [5, 2]])  # two points: a run
    np.testing.assert_array_equal(equally_spaced_runs(points[:1]), [[0, 1]])


@pytest.mark.parametrize("case", REFERENCE["waves"], ids=lambda c: c["sea"])
def test_one_ship_equals_the_numpy_reference(case):
    sea, x, t = SEAS[case["sea"]], np.array(case["x"]), case["t"]
    inertia, drag = morison_components(STRIPS, sea, x, t)
    close(inertia, case["inertia"])
    close(drag, case["drag"])
    close(morison_load(STRIPS, sea, x, t), np.add(case["inertia"], case["drag"]))
    velocity, acceleration = sea.kinematics(np.array(case["points"]), t)
    close(velocity, case["velocity"])
    close(acceleration, case["acceleration"])
    close(sea.elevation(np.array(case["points"]), t), case["elevation"])


def test_the_reference_has_runs_out_of_the_water_and_below_the_sea_bed():
    # where a run is clipped its points take the values at the surface or the bed (another branch)
    depths = []
    for case in REFERENCE["waves"]:
        x = np.array(case["x"])
        depths.append(x[2] + STRIPS.positions @ quaternion_to_rotation(x[3:7])[2])
    depths = np.array(depths)
    assert depths.min() < 0 < depths.max()
    assert (depths > SEAS["jonswap"].depth).any()


@pytest.mark.parametrize("case", REFERENCE["wind"])
def test_wind_equals_the_numpy_reference(case):
    nu, psi, speed, direction = np.array(case["nu"]), case["psi"], case["speed"], case["direction"]
    close(relative_wind(nu, psi, speed, direction), case["relative_wind"])
    close(blendermann_coefficients(case["relative_wind"][1], WINDAGE), case["coefficients"])
    close(wind_load(nu, psi, speed, direction, WINDAGE), case["load"])


def test_morison_batch_equals_single_calls_one_sea_and_a_sea_each():
    cases = REFERENCE["waves"]
    x = np.array([c["x"] for c in cases])
    t = 12.5
    sea = SEAS["jonswap"]
    parts = batch_morison_components(STRIPS.packed, STRIPS.runs, STRIPS.coefficients, sea.packed[None], x, t)
    loads = batch_morison_load(STRIPS.packed, STRIPS.runs, STRIPS.coefficients, sea.packed[None], x, t)
    for i in range(len(x)):
        single = morison_components(STRIPS, sea, x[i], t)
        np.testing.assert_array_equal(parts[i, 0], single[0])
        np.testing.assert_array_equal(parts[i, 1], single[1])
        np.testing.assert_array_equal(loads[i], morison_load(STRIPS, sea, x[i], t))
    # a sea per ship: the shorter ones padded with zero-amplitude components
    seas = [SEAS[c["sea"]] for c in cases]
    stacked = stack_seas(seas)
    assert stacked.shape == (len(seas), max(len(s.amplitude) for s in seas), SEA_COLUMNS)
    loads = batch_morison_load(STRIPS.packed, STRIPS.runs, STRIPS.coefficients, stacked, x, t)
    for i in range(len(x)):
        close(loads[i], morison_load(STRIPS, seas[i], x[i], t))


def test_wind_batch_equals_single_calls():
    cases = REFERENCE["wind"]
    nu = np.array([c["nu"] for c in cases])
    psi, speed, direction = (np.array([c[k] for c in cases]) for k in ("psi", "speed", "direction"))
    loads = batch_wind_load(WINDAGE.packed, nu, psi, speed, direction)
    for i in range(len(cases)):
        np.testing.assert_array_equal(loads[i], wind_load(nu[i], psi[i], speed[i], direction[i], WINDAGE))


def test_environment_loads_call_the_kernels():
    conditions = EnvironmentConditions(wind_speed=8.0, wave_mode="jonswap", wave_height=0.5, wave_period=3.0)
    loads = EnvironmentLoads(VESSEL, conditions)
    x = make_state([1.0, 2.0, 0.05, 0.02, 0.01, 0.4], [1.0, 0.1, 0.0, 0.0, 0.0, 0.02])
    wind, wave = loads.wrench(x, 0.0)
    np.testing.assert_array_equal(wave, morison_load(loads.strips, loads.waves, x, 0.0))
    assert np.abs(wind).max() > 0 and np.abs(wave).max() > 0


def point_by_point(sea, p0, dp, starts, counts, t, n):
    """The wave kinematics as the kernel computed them before its loops ran over the components
    innermost: component by component, point by point, in plain Python."""
    velocity, acceleration, elevation = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n)
    for a, omega, k, cos_chi, sin_chi, phase, norm, e2, d in sea.tolist():
        wa = omega * a
        w2a = omega * wa
        c_step, s_step, a_step, b_step = 1.0, 0.0, 1.0, 1.0
        for h in range(len(p0)):
            if counts[h] > 1 and (h == 0 or any(dp[h] != dp[h - 1])):
                step = -k * (dp[h, 0] * cos_chi + dp[h, 1] * sin_chi)
                c_step, s_step = math.cos(step), math.sin(step)
                a_step = math.exp(-k * dp[h, 2])
                b_step = 1.0 / a_step
            theta = omega * t - k * (p0[h, 0] * cos_chi + p0[h, 1] * sin_chi) + phase
            c, s = math.cos(theta), math.sin(theta)
            inside = False
            for j in range(counts[h]):
                if j > 0:
                    c, s = c * c_step - s * s_step, s * c_step + c * s_step
                zeta = p0[h, 2] + j * dp[h, 2]
                if zeta < 0.0:
                    decay_a, decay_b, inside = 1.0, e2, False
                elif zeta > d or not inside:
                    decay_a = math.exp(-k * min(zeta, d))
                    decay_b = e2 / decay_a if decay_a > 1e-300 else 0.0
                    inside = zeta <= d
                else:
                    decay_a, decay_b = decay_a * a_step, decay_b * b_step
                ch, sh = (decay_a + decay_b) / norm, (decay_a - decay_b) / norm
                horizontal_v, horizontal_a = wa * ch * c, -w2a * ch * s
                row = starts[h] + j
                velocity[row] += (horizontal_v * cos_chi, horizontal_v * sin_chi, -(wa * sh * s))
                acceleration[row] += (horizontal_a * cos_chi, horizontal_a * sin_chi, -(w2a * sh * c))
                elevation[row] += a * c
    return velocity, acceleration, elevation


def test_wave_kinematics_along_runs_equal_the_point_by_point_loop_bit_for_bit():
    from ship_disturbance.waves import _runs_kinematics

    rng = np.random.default_rng(3)
    seas = [SEAS["jonswap"].packed, WaveField.regular(0.3, 3.0, 10.0, 2.0).packed]
    seas.append(stack_seas([WaveField.jonswap_sea(0.5, 2.5, 3.3, 30.0, 1.0, 20, 3), SEAS["jonswap"]])[0])
    for trial in range(60):
        sea = seas[trial % 3]
        counts = rng.integers(1, 14, rng.integers(1, 4))
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        p0 = rng.normal(0.0, 3.0, (len(counts), 3))
        p0[:, 2] = rng.uniform(-1.0, 6.0, len(counts))  # some points above the water, some below the bed
        dp = rng.normal(0.0, 0.5, (len(counts), 3))
        if trial % 2:
            dp[:] = dp[0]  # runs that share their spacing, as a ship's two hulls
        n, t = int(counts.sum()), float(rng.uniform(0.0, 100.0))
        velocity, acceleration, elevation = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n)
        _runs_kinematics(sea, p0, dp, starts, counts, t, velocity, acceleration, elevation)
        expected = point_by_point(sea, p0, dp, starts, counts, t, n)
        for got, want in zip((velocity, acceleration, elevation), expected, strict=True):
            np.testing.assert_array_equal(got, want)
