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
    expected = {
        "displacement": nabla,
        "demihull_waterplane_area": A_h,
        "demihull_beam": B_h,
        "hull_spacing": s,
        "block_coefficient": nabla / (2 * L * B_h * T),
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
    added = [0.1 * m, 1.5 * m, 1.0 * m, 0.2 * I_g[0], 0.8 * I_g[1], 1.7 * I_g[2]]
    assert v["diagonal"] == pytest.approx(added, rel=1e-5)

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
    linear = [
        M[0] / v["surge_time_constant"],
        M[1] / v["sway_time_constant"],
        2 * v["heave_damping_ratio"] * w[2] * M[2],
        2 * v["roll_damping_ratio"] * w[3] * M[3],
        2 * v["pitch_damping_ratio"] * w[4] * M[4],
        M[5] / v["yaw_time_constant"],
    ]
    assert v["linear"] == pytest.approx(linear, rel=1e-5)
    cu, cv, cw = v["drag_coefficient_surge"], v["drag_coefficient_sway"], v["drag_coefficient_heave"]
    quadratic = [
        0.5 * rho * cu * 2 * B_h * T,
        0.5 * rho * cv * 2 * L * T,
        0.5 * rho * cw * A_wp,
        rho * cw * A_h * (s / 2) ** 3,
        2 * rho * cw * B_h * L**4 / 64,
        2 * rho * cv * T * L**4 / 64,
    ]
    assert v["quadratic"] == pytest.approx(quadratic, rel=1e-5)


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
