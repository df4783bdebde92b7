# paper_uncertain_compensated (roll held at zero, the path x^2 - y = 0, Q^u on, in the
# river's wind, waves and current) through the catamaran's real actuators.  The ship starts
# at rest, where rudders and fins give no force: what the roll constraint asks in waves goes
# to the residual (README, "Real actuators").
/**/plant:
  ros__parameters:
    control_input: actuators   # thrusters/<name>/thrust and /pos, the catamaran's set
    actuator_file: ""          # the packaged catamaran_actuators.yaml
    dt: 0.01
    duration: 60.0
    required_inputs: [control, disturbance]
    initial_pose: [3.095, 9.0, 0.0, 0.0, 0.0, 0.0]
    mass_uncertainty: 0.2      # deltaM = 20 % of M (paper sec. 6.2)
    force_uncertainty: 0.3     # deltaQ = 30 % of the model forces Q (paper sec. 6.2)
    current_speed: 0.3         # m/s, the river's current (the controller does not know it)
    current_direction: 90.0   # deg, flowing towards
/**/controller:
  ros__parameters:
    actuation:
      mode: constraints        # the fundamental equation solved for actuator forces
      actuator_file: ""        # the same set as the plant's
      dt: 0.01                 # the plant's step
    constraints:
      names: [roll, path]
      roll: {expression: "phi", alpha: 4.0, beta: 4.0}
      path: {expression: "x**2 - y", alpha: 1.0, beta: 2.0}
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
