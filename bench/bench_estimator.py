"""The estimator's cost per IMU sample, three ways, measured in this one run.

    .venv/bin/python bench/bench_estimator.py [--samples 2000] [--repeats 5]

One sample = one propagation over 10 ms and the IMU orientation's update (18 states), plus a
GNSS fix every 10th sample: what the estimator node does at 100 Hz.
- numpy: ship_sensors.estimator.Ekf(compiled=False), the reference formulas;
- numba: Ekf(compiled=True), the kernels of ship_sensors.ekf_kernel (the node's);
- filterpy (if installed; it is not a requirement): filterpy.kalman.KalmanFilter's predict(F, Q)
  and update(z, R, H) alone, with F and Q given (a lower bound for a filterpy filter: the
  Jacobian and the state propagation still cost on top of it).
Median microseconds per sample of `repeats` interleaved timings (the machine is shared).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from ship_sensors.compass import DEFAULT_SIGMA
from ship_sensors.estimator import Ekf, initial_state, noise_model
from ship_sensors.gnss import PRESETS as GNSS
from ship_sensors.imu import PRESETS as IMU

NOISE = noise_model(GNSS["rtk"], IMU["vrx"], DEFAULT_SIGMA, 0.01)
SAMPLE = (np.array([0.01, -0.02, 0.03]), np.array([0.1, 0.05, -9.8]))


def ekf_loop(compiled: bool, samples: int) -> float:
    ekf = Ekf(NOISE, compiled)
    s = initial_state(
        np.array([1.0, 2.0, 0.0, 0.05, 0.02, 0.5]), np.array([1.0, 0.0, 0.0]), (1.0, 0.1, 0.05), NOISE
    )
    ekf.predict(s, 10_000_000, SAMPLE)  # compiled: loaded or compiled before the timing
    ekf.update(s, "orientation", np.array([0.05, 0.02, 0.5]))
    start = time.perf_counter()
    for k in range(2, samples + 2):
        ekf.predict(s, k * 10_000_000, SAMPLE)
        ekf.update(s, "orientation", np.array([0.05, 0.02, 0.5]))
        if k % 10 == 0:
            ekf.update(s, "fix", np.array([1.0, 2.0, 0.0]))
    return (time.perf_counter() - start) / samples * 1e6


def filterpy_loop(samples: int) -> float | None:
    try:
        from filterpy.kalman import KalmanFilter
    except ImportError:
        return None
    kf = KalmanFilter(dim_x=18, dim_z=3)
    kf.P = np.eye(18)
    F = np.eye(18) + np.diag(np.full(15, 0.01), 3)
    Q = np.eye(18) * 1e-8
    H = np.zeros((3, 18))
    H[:, 6:9] = np.eye(3)
    Hf = np.zeros((3, 18))
    Hf[:, :3] = np.eye(3)
    R = np.eye(3) * 1e-4
    z = np.zeros(3)
    start = time.perf_counter()
    for k in range(samples):
        kf.predict(F=F, Q=Q)
        kf.update(z, R=R, H=H)
        if k % 10 == 0:
            kf.update(z, R=R, H=Hf)
    return (time.perf_counter() - start) / samples * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    times: dict[str, list[float]] = {"numpy": [], "numba": [], "filterpy (predict/update only)": []}
    for _ in range(args.repeats):
        times["numpy"].append(ekf_loop(False, args.samples))
        times["numba"].append(ekf_loop(True, args.samples))
        fp = filterpy_loop(args.samples)
        if fp is not None:
            times["filterpy (predict/update only)"].append(fp)
    print(f"estimator, us per IMU sample (median of {args.repeats}, {args.samples} samples each)")
    for name, values in times.items():
        print(f"  {name:32s} " + (f"{statistics.median(values):8.1f}" if values else "  not installed"))


if __name__ == "__main__":
    main()
