# sweeps/sensing_start.yaml for the baseline: adaptive LOS + PID (river_bend_los_pid) on
# ESTIMATED state from an unknown start, by the estimator's initial position sigma x error x
# GNSS grade, over seeds; the controller at 20 Hz (sweeps/bases/river_bend_los_pid_rtk.yaml).
#   ship-sim sweep sweeps/sensing_start_los_pid.yaml --out runs/sensing_start_los_pid
# 3 x 3 x 2 = 18 grid points x 2 seeds = 36 samples of 30 s.
description: LOS + PID on estimated state, by the estimator's initial position sigma and error
base: bases/river_bend_los_pid_rtk.yaml
samples: 2
seed: 23
duration: 30.0
pass:
  metric: cross_track_error.late_max_abs
  max: 1.0
parameters:
  estimator.initial_sigma.position: {grid: [0.01, 1.0, 3.0]}
  estimator.initial_error.position: {grid: [0.0, 1.0, 3.0]}
  sensors.gnss.preset: {grid: [sbas, standalone]}
