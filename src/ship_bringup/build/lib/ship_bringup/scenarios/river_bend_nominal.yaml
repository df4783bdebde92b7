# river_bend's sine centreline y = 5 sin(pi x / 40) (least radius of curvature 32.4 m) sailed
# at 1.5 m/s on the nominal catamaran with no current, wind or sea: the Udwadia-Kalaba
# controller's path group, roll held at zero, no Q^u.  Starts on the centreline at x = y = 0
# heading along the tangent, psi = atan2(pi/8, 1), at 1.5 m/s.  The same task for the
# baselines: river_bend_los_pid, river_bend_los_ismc, river_bend_backstepping.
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
    constraints:
      names: [roll]
      roll: {expression: "phi", alpha: 4.0, beta: 4.0}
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
    compensation:
      enabled: false
/**/recorder:
  ros__parameters:
    clients: [controller]
