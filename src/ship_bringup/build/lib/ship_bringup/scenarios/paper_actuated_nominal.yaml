# paper_nominal (roll and the path x^2 - y = 0, the nominal ship in calm water, no Q^u)
# through the catamaran's real actuators.
/**/plant:
  ros__parameters:
    control_input: actuators   # thrusters/<name>/thrust and /pos, the catamaran's set
    actuator_file: ""          # the packaged catamaran_actuators.yaml
    dt: 0.01                   # s, 100 Hz: the control rate of the paper's loop
    duration: 60.0             # s simulated
    required_inputs: [control]
    initial_pose: [3.095, 9.0, 0.0, 0.0, 0.0, 0.0]
    mass_uncertainty: 0.0
    force_uncertainty: 0.0
/**/controller:
  ros__parameters:
    actuation:
      mode: constraints        # the fundamental equation solved for actuator forces
      actuator_file: ""        # the same set as the plant's
      dt: 0.01                 # the plant's step
    constraints:
      names: [roll, path]
      roll: {expression: "phi", alpha: 4.0, beta: 4.0}       # critically damped, w = 2 rad/s
      path: {expression: "x**2 - y", alpha: 1.0, beta: 2.0}  # critically damped, w = 1 rad/s
    compensation:
      enabled: false
/**/recorder:
  ros__parameters:
    clients: [controller]
