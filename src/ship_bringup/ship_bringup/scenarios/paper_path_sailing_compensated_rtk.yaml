# paper_path_sailing_compensated on ESTIMATED state: the same uncertain ship, river, curve and gains,
# but the controller reads odometry/filtered (the estimator over RTK GNSS, a VRX-grade IMU and a
# compass, each with its rate and latency) and runs at 20 Hz (control_period 0.05 s; the plant, at
# 100 Hz, holds each command over 5 steps).  Sensor figures and sources: docs/sensors.md.
/**/plant:
  ros__parameters:
    dt: 0.01
    duration: 60.0
    required_inputs: [control, disturbance]
    initial_pose: [3.0, 9.0, 0.0, 0.0, 0.0, 1.4056476493802699]   # on y = x^2, psi along the tangent
    initial_velocity: [1.0, 0.0, 0.0, 0.0, 0.0, 0.00888643174623553]  # u = U, r = U kappa
    mass_uncertainty: 0.2      # deltaM = 20 % of M (paper sec. 6.2)
    force_uncertainty: 0.3     # deltaQ = 30 % of the model forces Q (paper sec. 6.2)
    current_speed: 0.3         # m/s, the river's current (the controller does not know it)
    current_direction: 90.0    # deg, flowing towards
/**/controller:
  ros__parameters:
    state_topic: odometry/filtered   # the estimate, not the plant's exact state
    control_period: 0.05             # s: 20 Hz (the runner gives it to the plant and the estimator)
    constraints:
      names: [roll]
      roll: {expression: "phi", alpha: 4.0, beta: 4.0}
    path:
      curve: "x**2 - y"
      speed: 1.0
      direction: -1
      alpha: 1.0
      beta: 2.0
      heading_alpha: 1.0
      heading_beta: 2.0
      speed_beta: 1.0
      speed_constraint: along_path
    compensation:
      enabled: true
      switching: cube          # the paper's (s/eps)^3
      discretisation: implicit # stable at 100 Hz; explicit diverges (see README)
      # the paper's gains (sec. 6.2)
      n: 6
      k: 10.0
      sigma: 1.0
      beta0: 10.0
      gamma: 0.035
      alpha_c: 2.0
      alpha0: 0.01
      epsilon: 0.01
/**/disturbance:
  ros__parameters:
    seed: 1
    wind: {enabled: true, speed: 8.0, direction: 45.0, gust_std: 1.0, gust_correlation_time: 10.0}
    waves: {mode: jonswap, height: 0.2, period: 2.5, gamma: 3.3, direction: 90.0, components: 100, water_depth: 5.0}
/**/recorder:
  ros__parameters:
    clients: [controller, disturbance]
/**/sensors:
  ros__parameters:
    seed: 1
    # GNSS: rtk grade (u-blox ZED-F9P data sheet), 10 Hz, delivered 50 ms after the fix
    gnss: {preset: rtk, rate: 10.0, latency: 5}
    # IMU: VRX's noise (gyro 0.009 rad/s, accel 0.021 m/s^2), 100 Hz, one step (10 ms) late
    imu: {preset: vrx, rate: 100.0, latency: 1}
    # compass: 0.5 deg, 10 Hz, 20 ms late
    compass: {sigma: 0.0087, rate: 10.0, latency: 2}
/**/estimator:
  ros__parameters:
    gnss: {preset: rtk}
    imu: {preset: vrx, rate: 100.0}
    compass: {sigma: 0.0087}
    # the start is known (a berth): the plant's initial pose and velocity, with these sigmas
    initial_pose: [3.0, 9.0, 0.0, 0.0, 0.0, 1.4056476493802699]
    initial_velocity: [1.0, 0.0, 0.0, 0.0, 0.0, 0.00888643174623553]
    initial_sigma: {position: 0.01, velocity: 0.05, angle: 0.02}
