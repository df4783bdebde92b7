# The sensing sweep of issue 23: where the Udwadia-Kalaba law (Q^c + Q^u, the paper's gains) on
# ESTIMATED state breaks, by GNSS grade x IMU grade x GNSS latency x control period, over seeds.
#   ship-sim sweep sweeps/sensing.yaml --out runs/sensing
# Each sample runs in-process: the plant, the controller (on odometry/filtered, holding its
# command over control_period), the disturbance, the sensor node and the estimator, each the
# node's own class (bit for bit the DDS graph's run: tests/test_sweep_sensing.py).  A sample's
# seed gives its sensors' noise and jitter and its sea; the estimator models the sensors'
# presets (a sample's sensors.gnss.preset / imu.preset is the estimator's too: docs/sweeps.md).
# 3 x 2 x 2 x 3 = 36 grid points x 2 seeds = 72 samples of 30 s (a few minutes on 2 cores).
# Wider: more seeds (samples: 10), a finer period grid (0.02 ... 0.1), GNSS latency 25 steps
# (docs/sensors.md's run), IMU latency (sensing_imu_latency.yaml: Q^u diverges from 2 steps), jitter
# (sensors.gnss.jitter: {integers: [0, 10]}), duration: 60.0 (the late window: its last 15 s).
description: Q^c + Q^u on estimated state, by GNSS and IMU grade, GNSS latency and control period
base: paper_path_sailing_compensated_rtk
samples: 2            # seeds: every grid point runs once per draw, each draw its own seed
seed: 23
duration: 30.0
pass:
  metric: cross_track_error.late_max_abs   # max |cross-track| over the last quarter, m
  max: 1.0                                 # the issue's SBAS bound: beyond it, off the path
parameters:
  sensors.gnss.preset: {grid: [rtk, sbas, standalone]}
  sensors.imu.preset: {grid: [vrx, tactical]}          # tactical: every IMU sigma / 10
  sensors.gnss.latency: {grid: [5, 50]}                # plant steps (dt 0.01 s): 50, 500 ms
  controller.control_period: {grid: [0.02, 0.05, 0.1]} # s: 50, 20, 10 Hz
