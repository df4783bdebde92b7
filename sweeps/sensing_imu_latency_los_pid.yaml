# sweeps/sensing_imu_latency.yaml for the baseline: adaptive LOS + PID (river_bend_los_pid) on
# ESTIMATED state (RTK), by IMU latency x control period, over seeds.
#   ship-sim sweep sweeps/sensing_imu_latency_los_pid.yaml --out runs/sensing_imu_latency_los_pid
# Base: sweeps/bases/river_bend_los_pid_rtk.yaml.  Periods: 20 Hz, 2 Hz, and 1 s (LOS + PID holds
# at 1 s, diverges at 1.5 s: sweeps/sensing_period_los_pid.yaml).
# 7 x 3 = 21 grid points x 2 seeds = 42 samples of 30 s.
description: LOS + PID on estimated state, by IMU latency and control period
base: bases/river_bend_los_pid_rtk.yaml
samples: 2
seed: 23
duration: 30.0
pass:
  metric: cross_track_error.late_max_abs
  max: 1.0
parameters:
  sensors.imu.latency: {grid: [1, 2, 3, 5, 10, 25, 50]}   # plant steps (dt 0.01 s): 10-500 ms
  controller.control_period: {grid: [0.05, 0.5, 1.0]}
