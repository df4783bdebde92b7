"""Plant-only simulation without ROS: the paper's initial state under a constant surge force.

python -m ship_plant.offline_run [--duration S] [--dt S] [--surge-force N]
"""

from __future__ import annotations

import argparse

import numpy as np

from .dynamics import ShipModel, make_state
from .integration import rk4_step, state_to_eta
from .vessel import load_vessel


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="simulated seconds")
    parser.add_argument("--dt", type=float, default=0.01, help="step, s")
    parser.add_argument("--surge-force", type=float, default=2.0e4, help="N, body x")
    args = parser.parse_args(argv)
    model = ShipModel(load_vessel())
    x = make_state([3.095, 9.0, 0.0, 0.0, 0.0, 0.0], np.zeros(6))
    tau = np.array([args.surge_force, 0, 0, 0, 0, 0])
    for _ in range(round(args.duration / args.dt)):
        x = rk4_step(model.state_derivative, x, tau, args.dt)
    eta = state_to_eta(x)
    print(f"t = {args.duration:.2f} s")
    print("eta [x y z m, phi theta psi rad] =", np.array2string(eta, precision=5))
    print("nu  [u v w m/s, p q r rad/s]    =", np.array2string(x[7:], precision=5))


if __name__ == "__main__":
    main()
