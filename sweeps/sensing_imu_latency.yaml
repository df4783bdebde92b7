# The IMU's latency (issue 23's open point): the Udwadia-Kalaba law (Q^c + Q^u, the paper's gains)
# on ESTIMATED state, by IMU latency x control period, with Q^u and without (Q^c alone), over seeds.
#   ship-sim sweep sweeps/sensing_imu_latency.yaml --out runs/sensing_imu_latency
# The sensors of paper_path_sailing_compensated_rtk (GNSS 10 Hz 50 ms late, VRX-grade IMU 100 Hz,
# compass 10 Hz 20 ms late), the IMU's samples delivered 1-50 plant steps (dt 0.01 s: 10-500 ms)
# after they are measured; the estimator fuses each at its stamp and predicts the estimate at a
# control instant over the latency from the last sample (docs/sensors.md).  Control periods below
# the law's break (0.09 s holds, 0.1 s diverges: sweeps/sensing_period.yaml), 0.09 s to see whether
# the latency moves it.  RTK only: the GNSS grade does not move where the law breaks (a first run
# with sbas too diverged where rtk did, to 0.1 s: docs/sensors.md).  The IMU latency breaks the Q^u
# loop, so compensation.enabled: false too (Q^c alone, the uncertainty uncompensated).
# 7 x 3 x 2 = 42 grid points x 2 seeds = 84 samples of 30 s.
description: Q^c + Q^u (and Q^c alone) on estimated state, by IMU latency and control period
base: paper_path_sailing_compensated_rtk
samples: 2
seed: 23
duration: 30.0
pass:
  metric: cross_track_error.late_max_abs   # max |cross-track| over the last quarter, m
  max: 1.0
parameters:
  controller.compensation.enabled: {grid: [true, false]}   # Q^u on (the paper's gains), off
  sensors.imu.latency: {grid: [1, 2, 3, 5, 10, 25, 50]}    # plant steps (dt 0.01 s): 10-500 ms
  controller.control_period: {grid: [0.02, 0.05, 0.09]}    # s: 50, 20, 11 Hz
