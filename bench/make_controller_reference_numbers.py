"""Reference numbers of the old numpy controller (bench/from_history.py), for the kernel tests.

    .venv/bin/python bench/make_controller_reference_numbers.py

writes src/ship_controller/test/reference_numbers.json: inputs and outputs of the constraint
rows (A, b, h, h_dot), Q^c, the switching law and its implicit solve, the compensator and
whole control steps, floats written with repr (exact).  The tests check the compiled
kernels against them to 1e-12 relative.  They depend on the packaged catamaran
(ship_plant/config/catamaran.yaml) and are to be made again, from the baseline, if it changes.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from from_history import baseline  # noqa: E402

old = baseline("baseline_controller_numpy")  # noqa: E402

from ship_controller.constraints import Constraint  # noqa: E402
from ship_controller.path import PathSpec, path_constraints  # noqa: E402
from ship_controller.uncertainty_control import CompensationGains  # noqa: E402
from ship_plant.dynamics import ShipModel, make_state  # noqa: E402
from ship_plant.vessel import load_vessel  # noqa: E402

ROOT = HERE.parent

# name -> constraint list (as plain data: name, expression, alpha, beta; or a path group)
CONSTRAINT_SETS = {
    "paper": {"constraints": [["roll", "phi", 3.0, 2.5], ["path", "x**2 - y", 3.0, 2.5]]},
    "mixed": {
        "constraints": [
            ["mix", "x*sin(t) + y*z - cos(psi) + theta**2", 0.7, 0.3],
            ["surge", "u - 2", 0.0, 0.5],
            ["yaw_rate", "r*cos(theta) + 0.1*v*t", 0.0, 1.5],
        ]
    },
    "sailing": {
        "constraints": [["roll", "phi", 4.0, 4.0]],
        "path": {"curve": "x**2 - y", "speed": 1.0, "direction": -1},
    },
    "sailing_surge": {
        "constraints": [["roll", "phi", 4.0, 4.0]],
        "path": {
            "curve": "(x - 3)**2 + (y + 1)**2 - 400",
            "speed": 1.5,
            "direction": 1,
            "speed_constraint": "surge",
        },
    },
}


def constraint_list(spec: dict) -> list[Constraint]:
    out = [Constraint(*c) for c in spec["constraints"]]
    if "path" in spec:
        out += path_constraints(PathSpec(**spec["path"]))
    return out


def random_states(rng, n: int):
    return [
        (rng.uniform(-5, 5, 6) * [1, 1, 1, 0.2, 0.2, 1], rng.normal(0, 1, 6), float(rng.uniform(0, 3)))
        for _ in range(n)
    ]


def constraints() -> list[dict]:
    rng = np.random.default_rng(20261215)
    cases = []
    for name, spec in CONSTRAINT_SETS.items():
        compiled = old.CompiledConstraints(constraint_list(spec))
        for eta, nu, t in random_states(rng, 8):
            ev = compiled.evaluate(eta, nu, t)
            cases.append(
                {
                    "set": name,
                    "eta": eta.tolist(),
                    "nu": nu.tolist(),
                    "t": t,
                    "A": ev.A.tolist(),
                    "b": ev.b.tolist(),
                    "value": ev.value.tolist(),
                    "rate": ev.rate.tolist(),
                }
            )
    return cases


def constraint_forces() -> list[dict]:
    rng = np.random.default_rng(1215)
    cases = []
    M_ship = load_vessel().mass_matrix
    for k in range(24):
        m = [1, 2, 3, 4, 5, 6, 7][k % 7]
        if k % 3 == 0:
            M = M_ship
        else:
            L = rng.normal(size=(6, 6))
            M = L @ L.T + 6 * np.eye(6) * rng.uniform(0.1, 10)
        A, b, Q = rng.normal(size=(m, 6)), rng.normal(size=m), rng.normal(size=6) * 10
        if k % 4 == 1 and m >= 2:  # a repeated row, conflicting demand
            A[-1] = A[0]
            b[-1] = b[0] + 1.0
        if k % 4 == 2 and m >= 2:  # a nearly dependent row: damped
            A[-1] = A[0] + 1e-4 * rng.normal(size=6)
        if k == 5:  # a zero row
            A[0] = 0.0
        tolerance = 1e-2 if k % 2 == 0 else 1e-3
        solution = old.ConstraintForce(M, tolerance).solve(A, b, Q)
        cases.append(
            {
                "M": np.asarray(M).tolist(),
                "A": A.tolist(),
                "b": b.tolist(),
                "Q": Q.tolist(),
                "tolerance": tolerance,
                "force": solution.force.tolist(),
                "conditioning": solution.conditioning,
                "residual": solution.residual,
                "damped": bool(solution.damped),
            }
        )
    return cases


def switching() -> dict:
    s = np.r_[np.linspace(-1, 1, 41), np.logspace(-9, 1, 21), -np.logspace(-9, 1, 21)]
    gains = CompensationGains()
    c, eps = gains.switching_gain, gains.epsilon
    out = {"s": s.tolist(), "gain": c, "epsilon": eps, "cases": []}
    for kind in old.SWITCHING_FUNCTIONS:
        for dt in (0.0, 1e-3, 1e-2, 0.1):
            x = old.implicit_switching_argument(kind, s, dt, c, eps)
            out["cases"].append(
                {
                    "kind": kind,
                    "dt": dt,
                    "implicit": x.tolist(),
                    "switching": old.switching(kind, s, c, eps).tolist(),
                }
            )
    return out


def compensator() -> list[dict]:
    rng = np.random.default_rng(151215)
    M = load_vessel().mass_matrix
    runs = []
    for kind in old.SWITCHING_FUNCTIONS:
        for form in old.DISCRETISATIONS:
            gains = CompensationGains(k=float(rng.uniform(1, 20)), epsilon=float(rng.uniform(1e-3, 1e-1)))
            comp = old.UncertaintyCompensator(M, gains, kind, form)
            steps = []
            for j in range(8):
                nu = rng.normal(0, 0.5, 6)
                dt = 0.0 if j == 0 else 0.01
                acc = rng.normal(0, 0.2, 6)
                Qu, s = comp.step(nu, dt, acc)
                steps.append(
                    {
                        "nu": nu.tolist(),
                        "dt": dt,
                        "acceleration": acc.tolist(),
                        "Qu": Qu.tolist(),
                        "s": s.tolist(),
                    }
                )
            runs.append(
                {"kind": kind, "discretisation": form, "k": gains.k, "epsilon": gains.epsilon, "steps": steps}
            )
    return runs


def control_steps() -> list[dict]:
    rng = np.random.default_rng(2026)
    vessel = load_vessel()
    nominal = ShipModel(vessel, current_ned=np.zeros(3))
    runs = []
    for name in ("paper", "sailing", "mixed"):
        for compensate in (True, False):
            compensator = old.UncertaintyCompensator(nominal.M) if compensate else None
            controller = old.ConstrainedMotionController(
                nominal, old.CompiledConstraints(constraint_list(CONSTRAINT_SETS[name])), compensator
            )
            steps = []
            for j in range(8):
                eta = np.array([3.0, 9.0, 0.0, 0.0, 0.0, 1.4]) + rng.normal(0, 0.05, 6)
                if j == 5:
                    eta[4] = np.pi / 2 - 1e-4  # within the singular pitch margin: no Q^c
                x = make_state(eta, rng.normal(0, 0.3, 6))
                t = 0.01 * j
                with np.errstate(all="ignore"):
                    out = controller.step(x, t)
                steps.append(
                    {
                        "x": x.tolist(),
                        "t": t,
                        "constraint_force": out.constraint_force.tolist(),
                        "uncertainty_force": out.uncertainty_force.tolist(),
                        "sliding_variable": out.sliding_variable.tolist(),
                        "A": out.constraints.A.tolist(),
                        "b": out.constraints.b.tolist(),
                        "value": out.constraints.value.tolist(),
                        "rate": out.constraints.rate.tolist(),
                        "singular": bool(out.singular),
                        "conditioning": out.conditioning,
                        "residual": out.residual,
                        "damped": bool(out.damped),
                    }
                )
            runs.append({"set": name, "compensate": compensate, "steps": steps})
    return runs


def main() -> None:
    data = {
        "made_by": "bench/make_controller_reference_numbers.py from baseline_controller_numpy",
        "constraint_sets": CONSTRAINT_SETS,
        "constraints": constraints(),
        "constraint_forces": constraint_forces(),
        "switching": switching(),
        "compensator": compensator(),
        "control_steps": control_steps(),
    }
    path = ROOT / "src" / "ship_controller" / "test" / "reference_numbers.json"
    path.write_text(json.dumps(data, indent=1, allow_nan=True) + "\n")
    print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
