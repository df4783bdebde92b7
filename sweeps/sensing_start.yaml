# An unknown start (issue 23's other open point): the Udwadia-Kalaba law (Q^c + Q^u, the paper's
# gains) on ESTIMATED state when the estimator does not start at a known berth, by the filter's
# prior x the start's true error x GNSS grade, over seeds; the controller at 20 Hz.
#   ship-sim sweep sweeps/sensing_start.yaml --out runs/sensing_start
# estimator.initial_sigma.position only widens the filter's prior (its initial covariance): its
# start is still initial_pose, the true berth.  estimator.initial_error.position adds an error
# to that start, north and east each normal with this sigma, drawn from the estimator's seed (a
# sweep gives it the sample's seed).  The diagonal (error = sigma) is a start the prior describes;
# error 0 only the wider prior; sigma 0.01 with an error, a filter told "at the berth" when not.
# 3 x 3 x 2 = 18 grid points x 2 seeds = 36 samples of 30 s.
description: Q^c + Q^u on estimated state, by the estimator's initial position sigma and error
base: paper_path_sailing_compensated_rtk
samples: 2
seed: 23
duration: 30.0
pass:
  metric: cross_track_error.late_max_abs
  max: 1.0
parameters:
  estimator.initial_sigma.position: {grid: [0.01, 1.0, 3.0]}  # m, 1 sigma, the filter's prior
  estimator.initial_error.position: {grid: [0.0, 1.0, 3.0]}   # m, 1 sigma per axis, the true error
  sensors.gnss.preset: {grid: [sbas, standalone]}
