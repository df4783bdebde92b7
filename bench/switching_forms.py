"""Explicit against implicit switching in the sampled loop, side by side (MATH.md, issue 4).

For each control rate, switching function and form: the time the loop diverged (|x^2 - y|
> 1e3 or a non-finite state) or the late path and roll errors.  Actual plant (deltaM 20 %,
deltaQ 30 %) under a steady unknown beam load, paper gains.
"""

from __future__ import annotations

import numpy as np

from ship_controller.constraints import CompiledConstraints, Constraint
from ship_controller.control_law import ConstrainedMotionController
from ship_controller.uncertainty_control import UncertaintyCompensator
from ship_plant.dynamics import ShipModel, make_state
from ship_plant.integration import rk4_step
from ship_plant.vessel import load_vessel

DURATION = 20.0
LOAD = np.array([0.0, 3000.0, 0.0, 3000.0, 0.0, 5000.0])


def trial(dt: float, kind: str, form: str) -> str:
    vessel = load_vessel()
    nominal, actual = ShipModel(vessel), ShipModel(vessel, mass_uncertainty=0.2, force_uncertainty=0.3)
    constraints = CompiledConstraints(
        [Constraint("roll", "phi", 4.0, 4.0), Constraint("path", "x**2 - y", 1.0, 2.0)]
    )
    controller = ConstrainedMotionController(
        nominal, constraints, UncertaintyCompensator(nominal.M, switching_function=kind, discretisation=form)
    )
    x = make_state([3.095, 9.0, 0, 0, 0, 0], np.zeros(6))
    steps = round(DURATION / dt)
    late_path, late_roll = 0.0, 0.0
    with np.errstate(all="ignore"):
        for k in range(steps):
            try:
                out = controller.step(x, k * dt)
            except np.linalg.LinAlgError:
                return f"diverged at t = {k * dt:.2f} s"
            h = out.constraints.value
            if not np.all(np.isfinite(x)) or abs(h[1]) > 1e3:
                return f"diverged at t = {k * dt:.2f} s"
            if k >= 0.75 * steps:
                late_path, late_roll = max(late_path, abs(h[1])), max(late_roll, abs(h[0]))
            x = rk4_step(actual.state_derivative, x, out.total + LOAD, dt)
    return f"stable: late |x^2-y| {late_path:.1e} m, |phi| {late_roll:.1e} rad"


def main() -> None:
    print(f"{'rate':>7} {'switching':>9} {'form':>9}  result over {DURATION:.0f} s")
    for dt in (0.01, 0.001):
        for kind in ("cube", "sat", "tanh"):
            for form in ("explicit", "implicit"):
                print(f"{1 / dt:5.0f}Hz {kind:>9} {form:>9}  {trial(dt, kind, form)}")


if __name__ == "__main__":
    main()
