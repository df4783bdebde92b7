import math

import numpy as np
import pytest

from ship_disturbance.wind import (
    GUST_BLOCK,
    GustProcess,
    Windage,
    batch_gust_step,
    blendermann_coefficients,
    relative_wind,
    wind_load,
)
from ship_plant.vessel import load_vessel

WINDAGE = Windage.from_vessel(load_vessel())
AT_REST = np.zeros(6)


@pytest.mark.parametrize("direction", [0.0, 45.0, 90.0, 135.0, 200.0, 300.0])
def test_wind_load_scales_with_speed_squared(direction):
    slow = wind_load(AT_REST, 0.3, 5.0, direction, WINDAGE)
    fast = wind_load(AT_REST, 0.3, 15.0, direction, WINDAGE)
    np.testing.assert_allclose(fast, 9.0 * slow, rtol=1e-12, atol=1e-9)
    assert np.abs(slow).max() > 0


def test_no_relative_wind_no_load():
    # heading north at 5 m/s under a 5 m/s wind from the south: the air moves with the ship
    nu = np.array([5.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(wind_load(nu, 0.0, 5.0, 180.0, WINDAGE), 0.0, atol=1e-12)


def test_head_wind_pushes_the_ship_astern():
    tau = wind_load(AT_REST, 0.0, 10.0, 0.0, WINDAGE)  # heading north, wind from north
    assert tau[0] < 0
    assert abs(tau[1]) < 1e-9 and abs(tau[5]) < 1e-9
    assert relative_wind(AT_REST, 0.0, 10.0, 0.0) == pytest.approx((10.0, 0.0))


def test_beam_wind_from_starboard_pushes_to_port_and_heels_to_port():
    tau = wind_load(AT_REST, 0.0, 10.0, 90.0, WINDAGE)  # heading north, wind from east (starboard)
    assert tau[1] < 0 and tau[3] < 0
    assert abs(tau[0]) < 0.05 * abs(tau[1])


def test_coefficients_are_symmetric_between_the_two_sides():
    for gamma in np.linspace(0.05, math.pi - 0.05, 17):
        cx, cy, ck, cn = blendermann_coefficients(gamma, WINDAGE)
        mx, my, mk, mn = blendermann_coefficients(-gamma, WINDAGE)
        assert (mx, my, mk, mn) == pytest.approx((cx, -cy, -ck, -cn))


def test_gusts_are_reproducible_and_have_the_stated_statistics():
    def series(seed):
        gust = GustProcess(2.0, 5.0, seed)
        return np.array([gust.step(0.1) for _ in range(200_000)])

    a, b, c = series(1), series(1), series(2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.std() == pytest.approx(2.0, rel=0.05)
    lag = 50  # 5 s = one correlation time
    assert np.corrcoef(a[:-lag], a[lag:])[0, 1] == pytest.approx(math.exp(-1), abs=0.05)


def test_gusts_draw_blocks_of_the_stream_one_by_one_numbers_and_step_as_the_formula():
    # the formula of the Python loop the kernel replaced, drawing one normal a step
    sigma, correlation_time, seed = 1.3, 7.0, 11
    rng = np.random.default_rng(seed)
    speed = sigma * rng.standard_normal()
    gust = GustProcess(sigma, correlation_time, seed)
    steps = np.random.default_rng(0).choice([0.0, 0.01, 0.1, 0.01000000000000001], 3 * GUST_BLOCK)
    for dt in steps:
        if dt > 0:
            decay = math.exp(-dt / correlation_time)
            speed = decay * speed + sigma * math.sqrt(1 - decay * decay) * rng.standard_normal()
        assert gust.step(float(dt)) == speed  # bit for bit
    # taken and put back: the stream goes on where it was
    stream = rng.standard_normal(GUST_BLOCK + 8)
    taken = gust.normals(5)
    np.testing.assert_array_equal(taken, stream[:5])
    gust.unread(taken[2:])
    np.testing.assert_array_equal(gust.normals(3), stream[2:5])
    np.testing.assert_array_equal(gust.normals(GUST_BLOCK + 3), stream[5:])


def test_batch_gust_step_equals_each_process_stepping_alone():
    sigmas, times, dts = np.array([0.0, 1.0, 2.5, 0.7]), np.array([10.0, 5.0, 2.0, 30.0]), [0.0, 0.01, 0.1]
    alone = [GustProcess(s, c, seed) for seed, (s, c) in enumerate(zip(sigmas, times, strict=True))]
    together = [GustProcess(s, c, seed) for seed, (s, c) in enumerate(zip(sigmas, times, strict=True))]
    speed = np.array([g.speed for g in together])
    normals = np.array([g.normals(GUST_BLOCK) for g in together])
    cursor = np.zeros(len(together), dtype=np.int64)
    for k in range(GUST_BLOCK - 1):
        dt = np.array([dts[(k + i) % 3] for i in range(len(alone))])
        batch_gust_step(speed, sigmas, times, dt, normals, cursor)
        np.testing.assert_array_equal(speed, [g.step(float(d)) for g, d in zip(alone, dt, strict=True)])
    assert cursor[0] == 0  # sigma = 0: no draw
