"""Reference numbers of the old numpy formulas (bench/from_history.py), for the kernel tests.

    .venv/bin/python bench/make_reference_numbers.py

writes src/ship_plant/test/reference_numbers.json and
src/ship_disturbance/test/reference_numbers.json: inputs and outputs, floats written with
repr (exact).  The tests check the compiled kernels against them to 1e-12 relative.  They
depend on the packaged catamaran (ship_plant/config/catamaran.yaml) and are to be made
again, from the baseline, if it changes.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from from_history import baseline  # noqa: E402

old = baseline("baseline_numpy")  # noqa: E402

from ship_plant.vessel import load_vessel  # noqa: E402

ROOT = HERE.parent


def states(rng, n: int, extra=()) -> list:
    out = [
        old.make_state(
            np.concatenate([rng.normal(0, 3, 2), rng.normal(0, 0.2, 1), rng.normal(0, 0.3, 3)]),
            rng.normal(0, 1.0, 6),
        )
        for _ in range(n)
    ]
    return out + [old.make_state(eta, nu) for eta, nu in extra]


def plant(vessel) -> dict:
    rng = np.random.default_rng(20261214)
    cases = []
    models = {
        "nominal": dict(),
        "current": dict(current_ned=np.array([0.3, -0.2, 0.0])),
        "uncertain_current": dict(
            mass_uncertainty=0.2, force_uncertainty=0.3, current_ned=np.array([0.0, 0.8, 0.0])
        ),
    }
    extra = [([0, 0, 0, 0.1, 1.4, -2.0], [2.0, -1.0, 0.3, 0.4, -0.2, 0.5])]  # near theta = 90 deg
    for name, kwargs in models.items():
        model = old.ShipModel(vessel, **kwargs)
        for x in states(rng, 6, extra):
            tau = rng.normal(0, 2e4, 6)
            R = old.quaternion_to_rotation(x[3:7])
            cases.append(
                {
                    "model": name,
                    "x": x.tolist(),
                    "tau": tau.tolist(),
                    "model_forces": model.model_forces(x[:3], R, x[7:]).tolist(),
                    "state_derivative": model.state_derivative(x, tau).tolist(),
                    "rk4_step": old.rk4_step(model.state_derivative, x, tau, 0.01).tolist(),
                    "rk4_step_3_substeps": old.rk4_step(model.state_derivative, x, tau, 0.05, 3).tolist(),
                    "rotation": R.tolist(),
                    "eta": old.state_to_eta(x).tolist(),
                }
            )
    angles = [rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi]).tolist() for _ in range(10)]
    return {
        "models": {k: {kk: np.asarray(vv).tolist() for kk, vv in v.items()} for k, v in models.items()},
        "cases": cases,
        "euler_to_quaternion": [[a, old.euler_to_quaternion(*a).tolist()] for a in angles],
    }


def disturbance(vessel) -> dict:
    rng = np.random.default_rng(1214)
    strips = old.HullStrips.from_vessel(vessel)
    seas = {
        "regular": old.WaveField.regular(0.5, 3.0, 90.0, 10.0, vessel["gravity"]),
        "jonswap": old.WaveField.jonswap_sea(0.5, 3.0, 3.3, 60.0, 10.0, 100, 5, vessel["gravity"]),
        "jonswap_deep": old.WaveField.jonswap_sea(1.0, 4.0, 2.0, -30.0, 1000.0, 40, 6, vessel["gravity"]),
    }
    extra = [
        ([1.0, 2.0, -0.5, 0.0, 0.3, 0.2], [0.5, 0.1, 0.0, 0.0, 0.1, 0.0]),  # bow out of the water
        ([0.0, 0.0, 9.5, 0.0, -0.3, 1.0], [0.5, 0.1, 0.0, 0.0, 0.1, 0.0]),  # stern below the sea bed
    ]
    waves = []
    for name, sea in seas.items():
        for x in states(rng, 5, extra):
            t = float(rng.uniform(0, 600))
            inertia, drag = old.morison_components(strips, sea, x, t)
            points = np.column_stack([rng.normal(0, 5, (4, 2)), [-0.2, 0.0, 0.7, 3.0]])
            velocity, acceleration = sea.kinematics(points, t)
            waves.append(
                {
                    "sea": name,
                    "x": x.tolist(),
                    "t": t,
                    "inertia": inertia.tolist(),
                    "drag": drag.tolist(),
                    "points": points.tolist(),
                    "velocity": velocity.tolist(),
                    "acceleration": acceleration.tolist(),
                    "elevation": sea.elevation(points, t).tolist(),
                }
            )
    windage = old.Windage.from_vessel(vessel)
    wind = []
    for _ in range(20):
        nu, psi = rng.normal(0, 2, 6), float(rng.uniform(-4, 4))
        speed, direction = float(rng.uniform(0, 20)), float(rng.uniform(-360, 360))
        v_rw, gamma = old.relative_wind(nu, psi, speed, direction)
        wind.append(
            {
                "nu": nu.tolist(),
                "psi": psi,
                "speed": speed,
                "direction": direction,
                "relative_wind": [v_rw, gamma],
                "coefficients": list(old.blendermann_coefficients(gamma, windage)),
                "load": old.wind_load(nu, psi, speed, direction, windage).tolist(),
            }
        )
    sea_fields = {
        name: {
            f: np.asarray(getattr(s, f)).tolist()
            for f in ("amplitude", "omega", "k", "direction", "phase", "depth")
        }
        for name, s in seas.items()
    }
    return {"seas": sea_fields, "waves": waves, "wind": wind}


def main() -> None:
    vessel = load_vessel()
    for package, data in (("ship_plant", plant(vessel)), ("ship_disturbance", disturbance(vessel))):
        path = ROOT / "src" / package / "test" / "reference_numbers.json"
        data = {
            "made_by": "bench/make_reference_numbers.py from baseline_numpy",
            **data,
        }
        path.write_text(json.dumps(data, indent=1) + "\n")
        print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
