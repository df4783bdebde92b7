import numpy as np
import pytest
from scipy.signal import welch

from ship_disturbance.loads import EnvironmentConditions, EnvironmentLoads
from ship_disturbance.morison import HullStrips, morison_components
from ship_disturbance.waves import WaveField, jonswap, wavenumber
from ship_plant.dynamics import make_state
from ship_plant.vessel import load_vessel

VESSEL = load_vessel()
AT_REST = make_state(np.zeros(6), np.zeros(6))


def test_dispersion_relation_and_its_deep_and_shallow_limits():
    omega = np.array([0.5, 1.0, 3.0])
    for depth in (2.0, 10.0, 1000.0):
        k = wavenumber(omega, depth)
        np.testing.assert_allclose(omega**2, 9.81 * k * np.tanh(k * depth), rtol=1e-12)
    np.testing.assert_allclose(wavenumber(omega, 1000.0), omega**2 / 9.81, rtol=1e-9)
    assert wavenumber(np.array([0.01]), 1.0)[0] == pytest.approx(0.01 / np.sqrt(9.81), rel=1e-4)


def single_strip(beam: float) -> HullStrips:
    """One strip 1 m long, `beam` wide and 1 m deep, centred 0.5 m below the surface."""
    return HullStrips(
        positions=np.array([[0.0, 0.0, 0.5]]),
        areas=np.array([[beam, 1.0, beam]]),
        volumes=np.array([beam * 1.0]),
        added_mass_coefficients=np.array([1.0, 1.0, 1.0]),
        drag_coefficients=np.array([1.0, 1.0, 1.0]),
        rho=1000.0,
    )


@pytest.mark.parametrize("beam,expect", [(2.0, "inertia"), (0.002, "drag")])
def test_inertia_dominates_at_small_keulegan_carpenter_and_drag_at_large(beam, expect):
    waves = WaveField.regular(1.0, 5.0, 90.0, depth=50.0)  # travelling east: along body y
    period = 5.0
    times = np.linspace(0, period, 200, endpoint=False)
    parts = np.array([morison_components(single_strip(beam), waves, AT_REST, t) for t in times])
    inertia, drag = np.abs(parts[:, 0, 1]).max(), np.abs(parts[:, 1, 1]).max()
    u_max = np.abs([waves.kinematics(np.array([[0, 0, 0.5]]), t)[0][0, 1] for t in times]).max()
    kc = u_max * period / beam  # Keulegan-Carpenter number on the sway axis
    if expect == "inertia":
        assert kc < 3 and inertia > 10 * drag
    else:
        assert kc > 1000 and drag > 10 * inertia


def test_ship_held_still_in_a_regular_wave_feels_the_wave_period():
    loads = EnvironmentLoads(
        VESSEL,
        EnvironmentConditions(wind_enabled=False, wave_mode="regular", wave_height=0.5, wave_period=3.0),
    )
    dt, n = 0.05, 4096
    sway = np.array([loads.wrench(AT_REST, k * dt)[1][1] for k in range(n)])
    spectrum = np.abs(np.fft.rfft(sway - sway.mean()))
    frequencies = np.fft.rfftfreq(n, dt)
    assert frequencies[np.argmax(spectrum)] == pytest.approx(1 / 3.0, abs=1 / (n * dt))


def test_long_irregular_series_recovers_the_jonswap_spectrum():
    hs, tp, gamma = 0.5, 3.0, 3.3
    sea = WaveField.jonswap_sea(hs, tp, gamma, 0.0, depth=50.0, components=400, seed=4)
    dt = 0.1
    t = np.arange(0, 6 * 3600, dt)  # six hours
    eta = np.cos(np.outer(t, sea.omega) + sea.phase) @ sea.amplitude  # elevation at the origin
    assert eta[123] == pytest.approx(sea.elevation(np.zeros((1, 2)), t[123])[0], abs=1e-12)
    # segments of 102 s: each Welch bin (0.06 rad/s) holds about 5 of the 400 components
    f, psd = welch(eta, fs=1 / dt, nperseg=1024)
    omega, s_measured = 2 * np.pi * f, psd / (2 * np.pi)  # one-sided, per rad/s
    # m0 = Hs^2 / 16, within 5 % (the bins cover [0.5, 3] wp, which holds ~99 % of the energy)
    assert eta.var() == pytest.approx(hs**2 / 16, rel=0.05)
    wp = 2 * np.pi / tp
    band = (omega > 0.8 * wp) & (omega < 1.6 * wp)
    np.testing.assert_allclose(s_measured[band], jonswap(omega[band], hs, tp, gamma), rtol=0.2)
    assert omega[np.argmax(s_measured)] == pytest.approx(wp, rel=0.05)


def test_same_seed_same_series_other_seed_another():
    def series(seed):
        conditions = EnvironmentConditions(
            wind_speed=8.0, gust_std=1.5, wave_mode="jonswap", wave_height=0.5, wave_period=3.0, seed=seed
        )
        loads = EnvironmentLoads(VESSEL, conditions)
        return np.array([np.concatenate(loads.wrench(AT_REST, 0.1 * k)) for k in range(300)])

    a, b, c = series(7), series(7), series(8)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
