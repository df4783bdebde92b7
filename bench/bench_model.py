"""Cost of the ROS-free model: one evaluation, one RK4 step, steps/s over 60 s simulated."""

from __future__ import annotations

import time

import numpy as np

from ship_plant.dynamics import ShipModel, make_state
from ship_plant.integration import rk4_step
from ship_plant.vessel import load_vessel


def per_call_us(fn, repeat: int) -> float:
    fn()
    start = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - start) / repeat * 1e6


def main() -> None:
    model = ShipModel(load_vessel(), current_ned=np.array([0.3, 0.2, 0.0]))
    x = make_state([3.095, 9.0, 0.1, 0.05, 0.02, 0.3], [1.0, 0.2, 0.05, 0.01, 0.01, 0.02])
    tau = np.array([2e4, 1e3, 0, 0, 0, 1e3])
    eval_us = per_call_us(lambda: model.state_derivative(x, tau), 20000)
    step_us = per_call_us(lambda: rk4_step(model.state_derivative, x, tau, 0.01), 5000)
    steps = 6000
    start = time.perf_counter()
    state = x
    for _ in range(steps):
        state = rk4_step(model.state_derivative, state, tau, 0.01)
    wall = time.perf_counter() - start
    print(f"model evaluation (state derivative): {eval_us:8.1f} us")
    print(f"RK4 step (4 evaluations):            {step_us:8.1f} us")
    print(f"60 s simulated at dt = 0.01 s:       {steps / wall:8.0f} steps/s  ({60.0 / wall:.0f}x real time)")


if __name__ == "__main__":
    main()
