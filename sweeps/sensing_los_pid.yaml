# The sensing sweep of sweeps/sensing.yaml for a baseline: adaptive LOS + PID (river_bend_los_pid)
# on estimated state, by GNSS grade x IMU grade x GNSS latency x control period, over seeds.
#   ship-sim sweep sweeps/sensing_los_pid.yaml --out runs/sensing_los_pid
# Its base (sweeps/bases/river_bend_los_pid_rtk.yaml) adds the sensors and the estimator of
# paper_path_sailing_compensated_rtk to river_bend_los_pid, the controller at 20 Hz on odometry/filtered.
# 3 x 2 x 2 x 3 = 36 grid points x 2 seeds = 72 samples of 30 s (wider: as sweeps/sensing.yaml;
# sweeps/sensing_period_los_pid.yaml goes on to 2 s).
description: LOS + PID on estimated state, by GNSS and IMU grade, GNSS latency and control period
base: bases/river_bend_los_pid_rtk.yaml
samples: 2
seed: 23
duration: 30.0
pass:
  metric: cross_track_error.late_max_abs
  max: 1.0
parameters:
  sensors.gnss.preset: {grid: [rtk, sbas, standalone]}
  sensors.imu.preset: {grid: [vrx, tactical]}
  sensors.gnss.latency: {grid: [5, 50]}
  controller.control_period: {grid: [0.05, 0.2, 0.5]}
