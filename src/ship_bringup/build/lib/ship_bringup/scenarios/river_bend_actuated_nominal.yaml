# river_bend_actuated with the nominal ship in calm water: the controller's model is the
# ship (no deltaM, deltaQ), no current, wind or waves, no Q^u.  What the actuators alone
# cost the constraints.
/**/plant:
  ros__parameters:
    control_input: actuators   # thrusters/<name>/thrust and /pos, the catamaran's set
    actuator_file: ""          # the packaged catamaran_actuators.yaml
    dt: 0.01
    duration: 60.0
    required_inputs: [control]
    initial_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.3741966805226849]   # psi = atan2(pi/8, 1)
    initial_velocity: [1.5, 0.0, 0.0, 0.0, 0.0, 0.0]
/**/controller:
  ros__parameters:
    actuation:
      mode: constraints        # the fundamental equation solved for actuator forces
      actuator_file: ""        # the same set as the plant's
      dt: 0.01                 # the plant's step
    constraints:
      names: [roll]
      roll: {expression: "phi", alpha: 4.0, beta: 4.0}
    path:
      curve: "y - 5.0*sin(pi*x/40.0)"
      speed: 1.5
      direction: 1             # along (f_y, -f_x) = (1, 0.393 cos(pi x / 40)): x growing, upstream
      alpha: 1.0
      beta: 2.0
      heading_alpha: 1.0
      heading_beta: 2.0
      speed_beta: 1.0
      speed_constraint: along_path
    compensation:
      enabled: false
      switching: cube
      discretisation: implicit
      n: 6
      k: 10.0
      sigma: 1.0
      beta0: 10.0
      gamma: 0.035
      alpha_c: 2.0
      alpha0: 0.01
      epsilon: 0.01
/**/recorder:
  ros__parameters:
    clients: [controller]
