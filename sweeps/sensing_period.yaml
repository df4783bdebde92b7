# Where between 20 Hz and 10 Hz the Udwadia-Kalaba law (Q^c + Q^u, the paper's gains) breaks, on
# the exact state (odom) and on the estimate (RTK, the sensors of paper_path_sailing_compensated_rtk),
# 60 s runs (sweeps/sensing.yaml: 30 s; on the exact state at 10 Hz it diverged only at 25.8 s).
#   ship-sim sweep sweeps/sensing_period.yaml --out runs/sensing_period
# 2 x 6 grid points x 2 seeds = 24 samples (the odom ones run no sensor or filter: a few seconds each).
description: Q^c + Q^u, control period 0.05-0.1 s, on the exact state and on the RTK estimate
base: paper_path_sailing_compensated_rtk
samples: 2
seed: 23
duration: 60.0
pass:
  metric: cross_track_error.late_max_abs
  max: 1.0
parameters:
  controller.state_topic: {grid: [odom, odometry/filtered]}
  controller.control_period: {grid: [0.05, 0.06, 0.07, 0.08, 0.09, 0.1]}
