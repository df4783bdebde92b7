"""Compile (or load from the on-disk cache) every numba kernel the nodes use, once.

`make venv` runs it after installing, so the first `make run` or test does not pay the
compilation (about 10 s on the project's 2-core machine). It runs the in-process closed
loop of the compensated river scenario for a few steps: the same calls the nodes make.
"""

from __future__ import annotations

import time

import numpy as np


def warm_kernels() -> None:
    """A 0.05 s closed loop of the compensated river scenario: every kernel called once."""
    from ship_controller.closed_loop import simulate
    from ship_controller.constraints import CompiledConstraints, Constraint
    from ship_controller.control_law import ConstrainedMotionController
    from ship_controller.uncertainty_control import UncertaintyCompensator
    from ship_disturbance.loads import EnvironmentConditions, EnvironmentLoads
    from ship_plant.dynamics import ShipModel, make_state
    from ship_plant.vessel import load_vessel

    vessel = load_vessel()
    nominal = ShipModel(vessel)
    plant = ShipModel(
        vessel, mass_uncertainty=0.2, force_uncertainty=0.3, current_ned=np.array([0.0, 0.3, 0.0])
    )
    # the controller node's own route: from the index of sets compiled before (no sympy then)
    constraints = CompiledConstraints.cached(
        [Constraint("roll", "phi", 4.0, 4.0), Constraint("path", "x**2 - y", 1.0, 2.0)]
    )
    controller = ConstrainedMotionController(nominal, constraints, UncertaintyCompensator(nominal.M))
    loads = EnvironmentLoads(
        vessel,
        EnvironmentConditions(
            wind_speed=8.0, gust_std=1.0, wave_mode="jonswap", wave_height=0.2, wave_period=2.5
        ),
    )
    simulate(
        plant,
        controller,
        make_state([3.095, 9.0, 0, 0, 0, 0], [0] * 6),
        0.01,
        0.05,
        disturbance=lambda x, t: sum(loads.wrench(x, t)),
    )


def main() -> None:
    start = time.monotonic()
    warm_kernels()
    from ship_sensors.ekf_kernel import warm_up  # the estimator's filter

    warm_up()
    print(f"kernels compiled or loaded in {time.monotonic() - start:.1f} s")


if __name__ == "__main__":
    main()
