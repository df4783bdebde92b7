"""The vessel file: every derived value follows from the values above it; bad files fail clearly."""

import copy
import math

import numpy as np
import pytest
import yaml

from ship_plant.vessel import VesselParameterError, default_vessel_file, load_vessel, vessel_from_dict

RAW = yaml.safe_load(default_vessel_file().read_text())


def test_derived_values_follow_from_their_formulas():
    v = load_vessel()
    rho, g = v["rho_water"], v["gravity"]
    L, B, D, T, m, A_wp = (
        v[k] for k in ("length", "beam_overall", "depth", "draught", "mass", "waterplane_area")
    )
    nabla = m / rho
    A_h = A_wp / 2
    B_h = A_h / (v["waterplane_coefficient"] * L)
    s = B - B_h
    KB = (5 * T / 2 - nabla / A_wp) / 3
    I_T = 2 * (A_h * B_h**2 / 12 + A_h * (s / 2) ** 2)
    I_L = 2 * A_h * L**2 / 12
    KG = v["kg_over_depth"] * D
    nabla_h = nabla / 2
    slenderness = L / nabla_h ** (1 / 3)
    expected = {
        "displacement": nabla,
        "demihull_waterplane_area": A_h,
        "demihull_beam": B_h,
        "hull_spacing": s,
        "block_coefficient": nabla / (2 * L * B_h * T),
        "wetted_surface": 2 * (1.7 * L * T + nabla_h / T),  # Denny-Mumford, per demi-hull
        "slenderness": slenderness,
        "form_factor": 3.03 * slenderness**-0.40,  # Couser et al. 1997, catamaran (1 + beta k)
        "kb": KB,
        "waterplane_inertia_transverse": I_T,
        "waterplane_inertia_longitudinal": I_L,
        "bm_transverse": I_T / nabla,
        "bm_longitudinal": I_L / nabla,
        "kg": KG,
        "gm_transverse": KB + I_T / nabla - KG,
        "gm_longitudinal": KB + I_L / nabla - KG,
    }
    for name, value in expected.items():
        assert v[name] == pytest.approx(value, rel=1e-5), name
    assert v["center_of_gravity"] == pytest.approx((0.0, 0.0, T - KG))
    I_g = [
        m * (v["roll_gyration_over_beam"] * B) ** 2,
        m * (v["pitch_gyration_over_length"] * L) ** 2,
        m * (v["yaw_gyration_over_length"] * L) ** 2,
    ]
    assert v["inertia_cg"] == pytest.approx(I_g, rel=1e-5)
    # Strip theory: half of the double body's ellipse/plate sections, the hulls' dipole interaction
    a22 = 0.5 * rho * math.pi * T**2
    a33 = 0.5 * rho * math.pi * (B_h / 2) ** 2
    double_body_area = 2 * nabla_h / L

    def interaction(m_a):
        return (m_a + rho * double_body_area) ** 2 / (2 * math.pi * rho * s**2 * m_a)

    k22, k33 = interaction(2 * a22), interaction(2 * a33)
    assert v["sway_interaction"] == pytest.approx(k22, rel=1e-5)
    assert v["heave_interaction"] == pytest.approx(k33, rel=1e-5)
    C_b = v["block_coefficient"]
    c22 = 1 + 0.16 * C_b * B_h / T - 5.1 * (B_h / L) ** 2  # Clarke et al. 1983, per demi-hull
    c66 = 1 / 12 + 0.017 * C_b * B_h / T - 0.33 * B_h / L
    A11 = 0.1 * m
    A33 = 2 * a33 * L * (1 - k33)
    added = [
        A11,
        2 * a22 * L * c22 * (1 + k22),
        A33,
        2 * a33 * L * (1 + k33) * (s / 2) ** 2 + 2 * L * rho * math.pi * T**4 / 16,
        A33 * L**2 / 12,
        2 * a22 * L**3 * c66 * (1 + k22) + A11 * (s / 2) ** 2,
    ]
    assert v["diagonal"] == pytest.approx(added, rel=1e-5)
    # the three the issue named, against the Otter ratios they replace (more than 2x apart)
    assert added[1] / m == pytest.approx(3.39, abs=0.01)
    assert added[3] / I_g[0] == pytest.approx(1.40, abs=0.01)

    M = np.diag(v.mass_matrix)
    w = np.sqrt(
        np.r_[
            np.nan,
            np.nan,
            rho * g * A_wp,
            rho * g * nabla * v["gm_transverse"],
            rho * g * nabla * v["gm_longitudinal"],
            np.nan,
        ]
        / M
    )
    d1, q1 = _surge_resistance_fit(v)
    linear = [
        d1,
        M[1] / v["sway_time_constant"],
        2 * v["heave_damping_ratio"] * w[2] * M[2],
        2 * v["roll_damping_ratio"] * w[3] * M[3],
        2 * v["pitch_damping_ratio"] * w[4] * M[4],
        M[5] / v["yaw_time_constant"],
    ]
    assert v["linear"] == pytest.approx(linear, rel=1e-5)
    cv, cw = v["drag_coefficient_sway"], v["drag_coefficient_heave"]
    quadratic = [
        q1,
        0.5 * rho * cv * 2 * L * T,
        0.5 * rho * cw * A_wp,
        rho * cw * A_h * (s / 2) ** 3,
        2 * rho * cw * B_h * L**4 / 64,
        2 * rho * cv * T * L**4 / 64,
    ]
    assert v["quadratic"] == pytest.approx(quadratic, rel=1e-5)


def _ittc_resistance(v, u):
    """R(u) = 1/2 rho S (1 + beta k) C_F u^2, C_F of the ITTC-57 line."""
    reynolds = u * v["length"] / v["kinematic_viscosity"]
    c_f = 0.075 / (np.log10(reynolds) - 2) ** 2
    return 0.5 * v["rho_water"] * v["wetted_surface"] * v["form_factor"] * c_f * u**2


def _surge_fit_speeds(v):
    low, high = v["resistance_fit_speeds"]
    return np.linspace(low, high, round((high - low) / 0.1) + 1)


def _surge_resistance_fit(v):
    """d1, q1 of d1 u + q1 u^2 fitted to the ITTC resistance, least squares of the relative error."""
    u = _surge_fit_speeds(v)
    r = _ittc_resistance(v, u)
    (d1, q1), *_ = np.linalg.lstsq(np.c_[u / r, u**2 / r], np.ones_like(u), rcond=None)
    return d1, q1


def test_surge_damping_reproduces_the_ittc_resistance():
    v = load_vessel()
    d1, q1 = v.linear_damping[0], v.quadratic_damping[0]
    u = _surge_fit_speeds(v)
    assert len(u) == 36 and u[0] == 0.5 and u[-1] == pytest.approx(4.0)
    r = _ittc_resistance(v, u)
    relative = (d1 * u + q1 * u**2 - r) / r
    assert np.abs(relative).max() < 0.056  # the file's "within 5.6 %"
    assert _ittc_resistance(v, 1.0) == pytest.approx(204, abs=0.5)
    assert _ittc_resistance(v, 3.0) == pytest.approx(1542, abs=0.5)
    assert d1 + q1 == pytest.approx(201, abs=0.5)
    assert 3 * d1 + 9 * q1 == pytest.approx(1551, abs=0.5)
    q_only, *_ = np.linalg.lstsq((u**2 / r)[:, None], np.ones_like(u), rcond=None)
    assert np.abs((q_only[0] * u**2 - r) / r).max() == pytest.approx(0.21, abs=0.005)  # "only within 21 %"
    exponent = math.log(r[-1] / r[0]) / math.log(u[-1] / u[0])
    assert exponent == pytest.approx(1.84, abs=0.005)  # "R grows as u^1.84 over the range"
    froude = u / math.sqrt(v["gravity"] * v["length"])
    assert froude[0] == pytest.approx(0.038, abs=5e-4) and froude[-1] == pytest.approx(0.301, abs=5e-4)


def _michell_wave_resistance(v, speed):
    """Michell's thin-ship wave resistance of two Wigley demi-hulls (L, B_h, T) at spacing s.

    Half-breadth y = B_h/2 (1 - (2x/L)^2)(1 - (z/T)^2); sec(theta) = cosh(w), so that
    sec^3(theta) d(theta) = cosh^2(w) dw; the x and z integrals in closed form.
    """
    rho, g = v["rho_water"], v["gravity"]
    L, B_h, T, s = v["length"], v["demihull_beam"], v["draught"], v["hull_spacing"]
    k0 = g / speed**2
    w = np.linspace(1e-6, 6.0, 200_001)
    lam = np.cosh(w)
    a = k0 * lam * L / 2
    x_integral = -B_h * 2j * (np.sin(a) - a * np.cos(a)) / a**2
    b = k0 * lam**2
    e = np.exp(-b * T)
    z_integral = (1 - e) / b - (2 / b**3 - e * (T**2 / b + 2 * T / b**2 + 2 / b**3)) / T**2
    k_y = k0 * lam * np.sqrt(lam**2 - 1)
    spectrum = np.abs(x_integral * z_integral) ** 2 * 4 * np.cos(k_y * s / 2) ** 2
    return 4 * rho * g**2 / (math.pi * speed**2) * np.trapezoid(spectrum * lam**2, w)


@pytest.mark.parametrize(
    "speed,newtons,share", [(1.0, 1.25, 0.006), (2.0, 89, 0.12), (3.0, 510, 0.33), (4.0, 2500, 0.95)]
)
def test_wave_resistance_estimate_in_the_file(speed, newtons, share):
    v = load_vessel()
    r_w = _michell_wave_resistance(v, speed)
    assert r_w == pytest.approx(newtons, rel=0.03)
    assert r_w / _ittc_resistance(v, speed) == pytest.approx(share, rel=0.06)


def test_windage_follows_from_its_formulas():
    v = load_vessel()
    L, B, D, T = v["length"], v["beam_overall"], v["depth"], v["draught"]
    ls, bs, hs = v["superstructure_length"], v["superstructure_breadth"], v["superstructure_height"]
    freeboard = D - T
    A_L = L * freeboard + ls * hs
    assert v["frontal_area"] == pytest.approx(B * freeboard + bs * hs, rel=1e-5)
    assert v["lateral_area"] == pytest.approx(A_L, rel=1e-5)
    centroid = (L * freeboard * freeboard / 2 + ls * hs * (freeboard + hs / 2)) / A_L
    assert v["centroid_height"] == pytest.approx(centroid, rel=1e-5)


def test_mass_matrix_is_symmetric_positive_definite():
    M = load_vessel().mass_matrix
    np.testing.assert_allclose(M, M.T)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def _broken(section, name, value):
    data = copy.deepcopy(RAW)
    if value is _DELETE:
        del data[section][name]
    else:
        data[section][name] = value
    return data


_DELETE = object()


@pytest.mark.parametrize(
    "section,name,value,message",
    [
        ("main_particulars", "mass", -1.0, "main_particulars.mass: must be > 0"),
        ("main_particulars", "mass", 0, "main_particulars.mass: must be > 0"),
        ("main_particulars", "mass", _DELETE, "main_particulars.mass: missing field"),
        ("main_particulars", "mass", "heavy", "main_particulars.mass: must be a number"),
        ("environment", "gravity", math.nan, "environment.gravity: must be finite"),
        ("added_mass", "diagonal", [1.0, 2.0], "added_mass.diagonal: must be a list of 6"),
        ("damping", "linear", [1, 1, 1, -1, 1, 1], "damping.linear: must be >= 0"),
        ("damping", "lineer", [1, 1, 1, 1, 1, 1], "damping.lineer: unknown field"),
        ("environment", "kinematic_viscosity", _DELETE, "environment.kinematic_viscosity: missing field"),
        ("environment", "kinematic_viscosity", 0.0, "environment.kinematic_viscosity: must be > 0"),
        (
            "assumptions",
            "resistance_fit_speeds",
            [0.5],
            "assumptions.resistance_fit_speeds: must be a list of 2",
        ),
        ("hull_form", "wetted_surface", _DELETE, "hull_form.wetted_surface: missing field"),
        ("added_mass", "sway_interaction", -0.1, "added_mass.sway_interaction: must be >= 0"),
        # the replaced surge time constant and frontal drag coefficient are refused, not ignored
        ("assumptions", "surge_time_constant", 20.0, "assumptions.surge_time_constant: unknown field"),
        ("assumptions", "drag_coefficient_surge", 0.5, "assumptions.drag_coefficient_surge: unknown field"),
    ],
)
def test_bad_values_name_the_field(section, name, value, message):
    with pytest.raises(VesselParameterError, match=message.replace(".", r"\.", 1)):
        vessel_from_dict(_broken(section, name, value), source="test.yaml")


def test_mass_matrix_not_positive_definite_is_rejected():
    data = copy.deepcopy(RAW)
    data["added_mass"]["diagonal"][1] = -2 * data["main_particulars"]["mass"]  # m22 = m - 2 m < 0
    with pytest.raises(VesselParameterError, match="not positive definite"):
        vessel_from_dict(data, source="test.yaml")


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(VesselParameterError, match="cannot read"):
        load_vessel(tmp_path / "nope.yaml")
