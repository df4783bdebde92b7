# Where LOS + PID (sweeps/sensing_los_pid.yaml's base) breaks by control period: it holds its
# river bend at every period of that sweep (to 0.5 s), so this one goes on to 2 s, on the exact
# state (odom) and on the RTK estimate, 60 s runs.
#   ship-sim sweep sweeps/sensing_period_los_pid.yaml --out runs/sensing_period_los_pid
# 2 x 4 grid points x 2 seeds = 16 samples.
description: LOS + PID, control period 0.5-2 s, on the exact state and on the RTK estimate
base: bases/river_bend_los_pid_rtk.yaml
samples: 2
seed: 23
duration: 60.0
pass:
  metric: cross_track_error.late_max_abs
  max: 1.0
parameters:
  controller.state_topic: {grid: [odom, odometry/filtered]}
  controller.control_period: {grid: [0.5, 1.0, 1.5, 2.0]}
