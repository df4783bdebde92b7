"""The actuator set: the shipped file's numbers, validation, channel dynamics and the force model."""

from __future__ import annotations

import copy
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from ship_plant.actuators import (
    ActuatorSetError,
    actuator_set_from_dict,
    default_actuator_file,
    load_actuator_set,
)
from ship_plant.vessel import load_vessel

RAW = yaml.safe_load(default_actuator_file().read_text())
SET = load_actuator_set()
RHO = 1000.0


def by_name(name: str) -> dict:
    return next(a for a in RAW["actuators"] if a["name"] == name)


def _michell():
    """catamaran.yaml's wave-resistance estimate, as test_vessel_parameters computes it."""
    path = Path(__file__).with_name("test_vessel_parameters.py")
    spec = importlib.util.spec_from_file_location("_vessel_tests_for_actuators", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module._michell_wave_resistance


def helmbold(aspect: float) -> float:
    return 2 * math.pi * aspect / (2 + math.sqrt(aspect**2 + 4))


# -- the shipped file ----------------------------------------------------------------------------
def test_shipped_set_channels_topics_and_forces():
    assert load_actuator_set("") == load_actuator_set(None) == SET
    assert [a.name for a in SET.actuators] == ["port", "starboard", "bow", "fin_port", "fin_starboard"]
    assert [c.name for c in SET.channels] == [
        "port.thrust",
        "port.angle",
        "starboard.thrust",
        "starboard.angle",
        "bow.thrust",
        "fin_port.angle",
        "fin_starboard.angle",
    ]
    assert SET.channels[0].topic == "thrusters/port/thrust"  # VRX 2.x: /wamv/thrusters/left/thrust
    assert SET.channels[1].topic == "thrusters/port/pos"  # and /wamv/thrusters/left/pos
    assert SET.n_forces == 7 and SET.force_names[1] == "port.rudder_lift"
    assert SET.channel_index("bow", "thrust") == 4
    assert SET.initial() == pytest.approx(np.zeros(7))


def test_shipped_numbers_follow_from_their_formulas():
    v = load_vessel()
    L, T, B_h, s = v["length"], v["draught"], v["demihull_beam"], v["hull_spacing"]
    port, bow, fin = by_name("port"), by_name("bow"), by_name("fin_port")
    # demi-hull centrelines
    assert port["position"][1] == pytest.approx(-s / 2, abs=1e-5)
    assert by_name("starboard")["position"][1] == pytest.approx(s / 2, abs=1e-5)
    # rudder: DNV area per demi-hull, Helmbold's slope at span D, stall at C_L,max 1.3
    A_R = T * L / 100 * (1 + 25 * (B_h / L) ** 2)
    assert port["rudder_area"] == pytest.approx(A_R, rel=1e-4)
    aspect = port["propeller_diameter"] ** 2 / A_R
    assert port["lift_slope"] == pytest.approx(helmbold(aspect), rel=1e-4)
    assert port["stall_angle"] == pytest.approx(1.3 / helmbold(aspect), rel=1e-4)
    assert port["angle"]["max"] == pytest.approx(math.radians(35), rel=1e-5)
    assert port["angle"]["max_rate"] == pytest.approx(math.radians(65 / 28), rel=1e-4)  # SOLAS
    # propeller: the power for Fn 0.5 with catamaran.yaml's resistance (fit + Michell), eta_D 0.55,
    # 15 % margin, in two; thrust 12.4 kgf/kW, within 10-13 and under Waertsilae's 0.9 (D P)^(2/3) kN
    U = 0.5 * math.sqrt(v["gravity"] * L)
    R = v.linear_damping[0] * U + v.quadratic_damping[0] * U**2 + _michell()(v, U)
    assert R == pytest.approx(23.65e3, rel=1e-3)
    power = R * U / 0.55 * 1.15 / 2 / 1e3
    assert power == pytest.approx(165, abs=1)
    kgf_per_kw = port["thrust"]["max"] / 9.81 / 165
    assert 10 <= kgf_per_kw <= 13 and kgf_per_kw == pytest.approx(12.36, abs=0.01)
    assert port["thrust"]["max"] < 0.9 * (port["propeller_diameter"] * 165) ** (2 / 3) * 1e3
    assert 2 * port["thrust"]["max"] > R
    assert port["thrust"]["min"] == pytest.approx(-0.6 * port["thrust"]["max"])
    # tunnel: 0.7 kW/m^2 of lateral windage at 12 kgf/kW, rounded to 0.5 kN
    assert bow["thrust"]["max"] == pytest.approx(round(0.7 * v["lateral_area"] * 12 * 9.81 / 500) * 500)
    assert bow["speed_loss_half_speed"] == pytest.approx(4 * 1852 / 3600, rel=1e-3)
    # fins: effective aspect ratio 2 b / c = 1.6 of a 0.8 m x 1.0 m fin, 25 deg, 25 deg/s
    assert fin["lift_slope"] == pytest.approx(helmbold(1.6), rel=1e-4)
    assert fin["stall_angle"] == fin["angle"]["max"] == pytest.approx(math.radians(25), rel=1e-5)
    assert fin["angle"]["max_rate"] == pytest.approx(math.radians(25), rel=1e-5)
    assert abs(fin["position"][1]) == pytest.approx(s / 2 + B_h / 2 + 0.4, abs=1e-3)


# -- validation ----------------------------------------------------------------------------------
def broken(edit) -> dict:
    data = copy.deepcopy(RAW)
    edit(data)
    return data


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d.update(extra=1), "extra"),
        (lambda d: d.pop("actuators"), "actuators"),
        (lambda d: d.update(actuators=[]), "actuators"),
        (lambda d: d["actuators"][0].pop("rudder_area"), "actuators.port.rudder_area"),
        (lambda d: d["actuators"][0].update(rudder_aera=0.3), "actuators.port.rudder_aera"),
        (lambda d: d["actuators"][0]["thrust"].pop("max"), "actuators.port.thrust.max"),
        (lambda d: d["actuators"][0]["thrust"].update(max_rte=1.0), "actuators.port.thrust.max_rte"),
        (lambda d: d["actuators"][0].pop("angle"), "actuators.port.angle"),
        (lambda d: d["actuators"][0]["thrust"].update(min=3e4), "actuators.port.thrust.min"),
        (lambda d: d["actuators"][0]["angle"].update(max=4.0), "actuators.port.angle.max"),
        (
            lambda d: d["actuators"][0]["angle"].update(time_constant=-1.0),
            "actuators.port.angle.time_constant",
        ),
        (lambda d: d["actuators"][0]["angle"].update(max_rate=0.0), "actuators.port.angle.max_rate"),
        (lambda d: d["actuators"][0].update(rudder_area=-0.3), "actuators.port.rudder_area"),
        (lambda d: d["actuators"][0].update(lift_slope=True), "actuators.port.lift_slope"),
        (lambda d: d["actuators"][0].update(stall_angle=2.0), "actuators.port.stall_angle"),
        (lambda d: d["actuators"][0].update(position=[0.0, 1.0]), "actuators.port.position"),
        (lambda d: d["actuators"][0].update(position=[0.0, float("nan"), 0.0]), "actuators.port.position"),
        (lambda d: d["actuators"][0].update(kind="jet"), "actuators.port.kind"),
        (lambda d: d["actuators"][1].update(name="port"), "actuators[1].name"),
        (lambda d: d["actuators"][1].update(name="star board"), "actuators[1].name"),
        (lambda d: d["actuators"][2].update(angle=d["actuators"][0]["angle"]), "actuators.bow.angle"),
        (lambda d: d["actuators"][2].update(speed_loss_half_speed=0), "actuators.bow.speed_loss_half_speed"),
        (
            lambda d: d["actuators"][3].update(lift_direction=[0.0, 0.0, -2.0]),
            "actuators.fin_port.lift_direction",
        ),
        (
            lambda d: d["actuators"][3].update(lift_direction=[1.0, 0.0, 0.0]),
            "actuators.fin_port.lift_direction",
        ),
    ],
)
def test_a_bad_file_is_refused_naming_the_field(edit, field):
    with pytest.raises(
        ActuatorSetError, match=r"actuator file <dict>: " + field.replace("[", r"\[").replace(".", r"\.")
    ):
        actuator_set_from_dict(broken(edit))


def test_unreadable_and_invalid_files_are_named(tmp_path):
    with pytest.raises(ActuatorSetError, match="cannot read"):
        load_actuator_set(tmp_path / "none.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("actuators: [\n")
    with pytest.raises(ActuatorSetError, match="not valid YAML"):
        load_actuator_set(bad)
    with pytest.raises(ActuatorSetError, match="top level"):
        actuator_set_from_dict([1, 2])


def test_tunnel_speed_loss_is_optional():
    data = broken(lambda d: d["actuators"][2].pop("speed_loss_half_speed"))
    s = actuator_set_from_dict(data)
    nu = np.array([3.0, 0, 0, 0, 0, 0])
    B, lo, hi = s.force_matrix(nu, RHO)
    assert hi[4] == pytest.approx(4500.0)


# -- channel dynamics ----------------------------------------------------------------------------
def test_respond_is_the_exact_first_order_lag_when_the_rate_does_not_bind():
    i = SET.channel_index("port", "thrust")
    tau, cmd = SET.time_constants[i], np.zeros(7)
    cmd[i] = 1000.0  # a small step: the lag's slope 500 N/s stays under 5 kN/s
    x = SET.respond(SET.initial(), cmd, 0.3)
    assert x[i] == pytest.approx(1000.0 * (1 - math.exp(-0.3 / tau)), rel=1e-12)
    # exact over any dt: two steps of dt equal one of 2 dt
    x2 = SET.respond(SET.respond(SET.initial(), cmd, 0.15), cmd, 0.15)
    assert x2[i] == pytest.approx(x[i], rel=1e-12)
    assert np.all(x[np.arange(7) != i] == 0.0)


def test_respond_limits_the_rate_and_holds_the_bounds():
    big = SET.upper * 10  # far beyond every bound
    x = SET.initial()
    dt = 0.01
    for _ in range(3000):
        new = SET.respond(x, big, dt)
        assert np.all(np.abs(new - x) <= SET.max_rates * dt * (1 + 1e-12))
        assert np.all((SET.lower <= new) & (new <= SET.upper))
        x = new
    assert x == pytest.approx(SET.upper, rel=1e-6)  # 30 s: every channel reached its clipped command
    # the rudder at 2.32 deg/s needs 15 s to hard over
    y = SET.respond(SET.initial(), big, 1.0)
    j = SET.channel_index("port", "angle")
    assert y[j] == pytest.approx(SET.max_rates[j] * 1.0)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(-1e6, 1e6), min_size=7, max_size=7),
    st.lists(st.floats(-1e6, 1e6), min_size=7, max_size=7),
    st.floats(1e-4, 10.0),
)
def test_respond_never_leaves_the_bounds(start, command, dt):
    x = SET.respond(np.clip(start, SET.lower, SET.upper), np.array(command), dt)
    assert np.all((SET.lower <= x) & (x <= SET.upper))


def test_a_zero_time_constant_is_rate_limited_only():
    data = broken(lambda d: d["actuators"][0]["angle"].update(time_constant=0.0))
    s = actuator_set_from_dict(data)
    cmd = np.zeros(7)
    cmd[1] = 0.01
    assert s.respond(s.initial(), cmd, 1.0)[1] == pytest.approx(0.01)


# -- the force model -----------------------------------------------------------------------------
AZIMUTH_SET = actuator_set_from_dict(
    {
        "actuators": [
            {
                "name": "pod",
                "kind": "azimuth",
                "position": [-6.0, 0.0, 1.0],
                "thrust": {"min": 0.0, "max": 1e4, "time_constant": 1.0, "max_rate": 1e3},
                "angle": {"min": -math.pi, "max": math.pi, "time_constant": 0.5, "max_rate": 0.5},
            },
            {
                "name": "main",
                "kind": "propeller",
                "position": [-8.0, 1.0, 0.5],
                "thrust": {"min": -5e3, "max": 1e4, "time_constant": 1.0, "max_rate": 1e3},
            },
        ]
    }
)


def random_forces(s, nu: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """f inside the deliverable set: each rudder's lift within what its own thrust's slipstream gives."""
    B, lo, hi = s.force_matrix(nu, RHO)
    f = rng.uniform(lo, hi)
    for a in s.actuators:
        if a.kind == "propeller_rudder":
            k = s.force_names.index(f"{a.name}.thrust")
            d = np.zeros(s.n_channels)
            d[s.channel_index(a.name, "thrust")] = f[k]
            _, lo2, hi2 = s.force_matrix(nu, RHO, delivered=d)
            f[k + 1] = rng.uniform(lo2[k + 1], hi2[k + 1])
    return f


@settings(max_examples=200, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.floats(-3.0, 6.0),
    st.floats(-1.0, 1.0),
    st.floats(-0.2, 0.2),
    st.floats(-0.1, 0.1),
    st.sampled_from(["catamaran", "azimuth"]),
)
def test_delivered_commands_give_the_force_matrix_wrench(seed, u, v, q, r, which):
    s = SET if which == "catamaran" else AZIMUTH_SET
    nu = np.array([u, v, 0.0, 0.0, q, r])
    rng = np.random.default_rng(seed)
    f = random_forces(s, nu, rng)
    B, lo, hi = s.force_matrix(nu, RHO)
    cmd = s.commands_from_forces(f, nu, RHO)
    assert np.all((s.lower <= cmd) & (cmd <= s.upper))
    delivered = s.respond(s.initial(), cmd, 1e4)  # long enough: the lags and rates have settled
    assert delivered == pytest.approx(cmd, abs=1e-9)
    tau = s.generalised_force(delivered, nu, RHO)
    assert tau == pytest.approx(B @ f, rel=1e-9, abs=1e-6)


def test_fin_lift_grows_with_u_squared_and_vanishes_without_flow():
    d = np.zeros(7)
    d[SET.channel_index("fin_port", "angle")] = 0.2
    at = {u: SET.generalised_force(d, np.array([u, 0, 0, 0, 0, 0]), RHO) for u in (0.0, 1.0, 2.0, -2.0)}
    assert at[0.0] == pytest.approx(np.zeros(6), abs=1e-12)
    assert at[2.0] == pytest.approx(4 * at[1.0], rel=1e-12)
    assert at[-2.0] == pytest.approx(-at[2.0], rel=1e-12)  # flow from astern reverses the lift
    fin = SET.actuators[3]
    lift = 0.5 * RHO * fin.fin_area * fin.lift_slope * 0.2 * 1.0
    assert at[1.0][2] == pytest.approx(-lift)  # up (-z) at a positive angle
    assert at[1.0][3] == pytest.approx(fin.position[1] * -lift)  # K = y Z
    assert at[1.0][[0, 1, 4, 5]] == pytest.approx(np.zeros(4), abs=1e-9)  # at x = 0: no pitch
    _, lo, hi = SET.force_matrix(np.array([2.0, 0, 0, 0, 0, 0]), RHO)
    _, lo1, hi1 = SET.force_matrix(np.array([1.0, 0, 0, 0, 0, 0]), RHO)
    assert hi[5] == pytest.approx(4 * hi1[5])


def test_rudder_gives_nothing_without_flow_and_lifts_in_the_slipstream():
    i_t, i_a = SET.channel_index("port", "thrust"), SET.channel_index("port", "angle")
    d = np.zeros(7)
    d[i_a] = 0.3
    still = np.zeros(6)
    assert SET.generalised_force(d, still, RHO) == pytest.approx(np.zeros(6), abs=1e-12)
    B, lo, hi = SET.force_matrix(still, RHO, delivered=np.zeros(7))
    assert lo[1] == hi[1] == 0.0
    f = np.zeros(7)
    f[1] = 1000.0  # a lift without flow: no angle delivers it
    assert SET.commands_from_forces(f, still, RHO)[i_a] == 0.0
    # the slipstream of the thrust alone: V^2 = 8 T / (rho pi D^2)
    d[i_t] = 10000.0
    rudder = SET.actuators[0]
    tau = SET.generalised_force(d, still, RHO)
    v2 = 8 * 10000.0 / (RHO * math.pi * rudder.propeller_diameter**2)
    lift = 0.5 * RHO * rudder.rudder_area * rudder.lift_slope * 0.3 * v2
    assert tau[1] == pytest.approx(lift)
    assert tau[5] == pytest.approx(rudder.rudder_position[0] * lift - rudder.position[1] * 10000.0)
    # astern thrust blows away from the rudder: no slipstream
    d[i_t] = -10000.0
    assert SET.generalised_force(d, still, RHO)[1] == 0.0


def test_beyond_stall_the_lift_is_held():
    i_a = SET.channel_index("port", "angle")
    nu = np.array([2.0, 0, 0, 0, 0, 0])
    d = np.zeros(7)
    stall = SET.actuators[0].stall_angle
    d[i_a] = stall
    at_stall = SET.generalised_force(d, nu, RHO)
    d[i_a] = SET.upper[i_a]
    assert SET.generalised_force(d, nu, RHO) == pytest.approx(at_stall)
    f = np.zeros(7)
    f[1] = 10 * SET.force_matrix(nu, RHO)[2][1]
    assert SET.commands_from_forces(f, nu, RHO)[i_a] == pytest.approx(stall)


def test_tunnel_force_halves_at_its_half_speed():
    i = SET.channel_index("bow", "thrust")
    d = np.zeros(7)
    d[i] = 4000.0
    u_half = SET.actuators[2].speed_loss_half_speed
    at0 = SET.generalised_force(d, np.zeros(6), RHO)
    at = SET.generalised_force(d, np.array([u_half, 0, 0, 0, 0, 0]), RHO)
    assert at0[1] == pytest.approx(4000.0) and at[1] == pytest.approx(2000.0)
    assert at0[5] == pytest.approx(7.0 * 4000.0) and at0[3] == pytest.approx(-0.8 * 4000.0)


def test_azimuth_angle_is_atan2_and_held_at_zero_force():
    s = AZIMUTH_SET
    nu = np.zeros(6)
    cmd = s.commands_from_forces(np.array([0.0, 3000.0, 0.0]), nu, RHO)
    assert cmd[0] == pytest.approx(3000.0) and cmd[1] == pytest.approx(math.pi / 2)
    assert s.commands_from_forces(np.zeros(3), nu, RHO)[1] == 0.0
    held = np.array([0.0, 1.2, 0.0])
    assert s.commands_from_forces(np.zeros(3), nu, RHO, delivered=held)[1] == pytest.approx(1.2)
