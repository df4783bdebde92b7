# river_bend_los_pid (adaptive LOS + PID autopilot, the baseline's river bend) on ESTIMATED state:
# the sensors and the estimator of paper_path_sailing_compensated_rtk (RTK GNSS 10 Hz 50 ms late,
# a VRX-grade IMU 100 Hz 10 ms late, a 0.5 deg compass 10 Hz 20 ms late), the controller on
# odometry/filtered at 20 Hz.  The base of sweeps/sensing_los_pid.yaml (docs/sensors.md).
/**/plant:
  ros__parameters:
    dt: 0.01
    duration: 60.0
    required_inputs: [control]
    initial_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.3741966805226849]
    initial_velocity: [1.5, 0.0, 0.0, 0.0, 0.0, 0.0]
    mass_uncertainty: 0.0
    force_uncertainty: 0.0
/**/controller:
  ros__parameters:
    state_topic: odometry/filtered
    control_period: 0.05
    baseline:
      law: los_pid
      roll_alpha: 4.0
      roll_beta: 4.0
    path:
      curve: "y - 5.0*sin(pi*x/40.0)"
      speed: 1.5
      direction: 1
      alpha: 1.0
      beta: 2.0
      heading_alpha: 1.0
      heading_beta: 2.0
      speed_beta: 1.0
      speed_constraint: along_path
/**/recorder:
  ros__parameters:
    clients: [controller]
/**/sensors:
  ros__parameters:
    seed: 1
    gnss: {preset: rtk, rate: 10.0, latency: 5}
    imu: {preset: vrx, rate: 100.0, latency: 1}
    compass: {sigma: 0.0087, rate: 10.0, latency: 2}
/**/estimator:
  ros__parameters:
    gnss: {preset: rtk}
    imu: {preset: vrx, rate: 100.0}
    compass: {sigma: 0.0087}
    initial_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.3741966805226849]
    initial_velocity: [1.5, 0.0, 0.0, 0.0, 0.0, 0.0]
    initial_sigma: {position: 0.01, velocity: 0.05, angle: 0.02}
