"""Cost of one control step (Q^c + Q^u) beside a naive formulation of the same step.

Naive: A and b by sympy substitution each call (not compiled), M^1/2 and M^-1/2 recomputed
(scipy sqrtm) each call.  Both share the pseudo-inverse and the compensator; the naive
result is checked to equal the fast one.
"""

from __future__ import annotations

import time

import numpy as np
import sympy as sp
from scipy.linalg import sqrtm

from ship_controller.constraints import (
    ETA,
    NU,
    CompiledConstraints,
    Constraint,
    T,
    derive_rows,
    parse_constraint,
    symbolic_jacobian,
)
from ship_controller.control_law import ConstrainedMotionController
from ship_controller.uncertainty_control import UncertaintyCompensator
from ship_plant.dynamics import ShipModel, make_state
from ship_plant.integration import state_to_eta
from ship_plant.kinematics import quaternion_to_rotation
from ship_plant.vessel import load_vessel

CONSTRAINTS = [Constraint("roll", "phi", 4.0, 4.0), Constraint("path", "x**2 - y", 1.0, 2.0)]


class NaiveController:
    def __init__(self, nominal: ShipModel) -> None:
        self.nominal = nominal
        J = symbolic_jacobian()
        self.rows = [derive_rows(parse_constraint(c), c, J) for c in CONSTRAINTS]
        self.compensator = UncertaintyCompensator(nominal.M)
        self.last_t = None

    def step(self, x, t):
        M = self.nominal.M
        R = quaternion_to_rotation(x[3:7])
        nu = x[7:]
        Q = self.nominal.model_forces(x[:3], R, nu)
        values = dict(zip((*ETA, *NU, T), (*state_to_eta(x), *nu, t), strict=True))
        A = np.array([[float(sp.sympify(a).subs(values)) for a in row[0]] for row in self.rows])
        b = np.array([float(row[1].subs(values)) for row in self.rows])
        M_half = np.real(sqrtm(M))
        M_inv_half = np.linalg.inv(M_half)
        Qc = M_half @ np.linalg.pinv(A @ M_inv_half) @ (b - A @ np.linalg.solve(M, Q))
        dt = 0.0 if self.last_t is None else t - self.last_t
        self.last_t = t
        Qu, _ = self.compensator.step(nu, dt, np.linalg.solve(M, Q + Qc))
        return Qc + Qu


def time_steps(step, states, dt) -> float:
    start = time.perf_counter()
    for k, x in enumerate(states):
        step(x, k * dt)
    return (time.perf_counter() - start) / len(states) * 1e6


def main() -> None:
    nominal = ShipModel(load_vessel())
    rng = np.random.default_rng(0)
    states = [
        make_state([3 + rng.normal(), 9 + rng.normal(), 0, 0.01, 0.01, 0.1], rng.normal(0, 0.1, 6))
        for _ in range(300)
    ]
    fast = ConstrainedMotionController(
        nominal, CompiledConstraints(CONSTRAINTS), UncertaintyCompensator(nominal.M)
    )
    naive = NaiveController(nominal)
    np.testing.assert_allclose(
        naive.step(states[0], 0.0), fast.step(states[0], 0.0).total, rtol=1e-8, atol=1e-6
    )
    fast = ConstrainedMotionController(
        nominal, CompiledConstraints(CONSTRAINTS), UncertaintyCompensator(nominal.M)
    )
    naive = NaiveController(nominal)
    fast_us = time_steps(lambda x, t: fast.step(x, t).total, states * 10, 0.01)
    naive_us = time_steps(naive.step, states, 0.01)
    print(f"control step Q^c + Q^u (compiled):           {fast_us:9.1f} us")
    print(f"naive step (sympy subs, sqrtm each call):    {naive_us:9.1f} us")
    print(f"ratio naive / compiled:                      {naive_us / fast_us:9.1f}")


if __name__ == "__main__":
    main()
