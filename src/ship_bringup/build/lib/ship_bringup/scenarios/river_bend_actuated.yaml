# river_bend through real actuators: the catamaran's two propellers with rudders, bow
# tunnel thruster and two roll fins (ship_plant/config/catamaran_actuators.yaml) instead of
# the ideal 6-DOF force.  The controller solves the fundamental equation for the actuator
# forces (actuation.mode constraints) within what each can reach in a step; what they cannot
# do is reported per constraint on /diagnostics.  Same river, ship, path and gains; the
# roll row has a low priority (actuation.weights.roll): the fins cannot hold roll in waves.
# It does not hold the path (README, "Real actuators": 30 s, cross-track 24 m, Q^u wound up
# to 1e8 N): the unknown 0.8 m/s current's Munk moment and the waves ask more, and faster,
# than the actuators give, and Q^u's sliding mode winds up when its force is not applied.
/**/plant:
  ros__parameters:
    control_input: actuators   # thrusters/<name>/thrust and /pos, the catamaran's set
    actuator_file: ""          # the packaged catamaran_actuators.yaml
    dt: 0.01
    duration: 60.0
    required_inputs: [control, disturbance]
    initial_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.3741966805226849]   # psi = atan2(pi/8, 1)
    initial_velocity: [1.5, 0.0, 0.0, 0.0, 0.0, 0.0]
    mass_uncertainty: 0.2
    force_uncertainty: 0.3
    current_speed: 0.8         # m/s, stronger than the paper's river (0.3 m/s)
    current_direction: 180.0   # deg, flowing towards: downstream, against the ship
/**/controller:
  ros__parameters:
    actuation:
      mode: constraints        # the fundamental equation solved for actuator forces
      actuator_file: ""        # the same set as the plant's
      dt: 0.01                 # the plant's step
      weights: {roll: 0.01}      # the path rows first where both cannot be met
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
      enabled: true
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
/**/disturbance:
  ros__parameters:
    seed: 3
    wind: {enabled: true, speed: 8.0, direction: 45.0, gust_std: 1.0, gust_correlation_time: 10.0}
    waves: {mode: jonswap, height: 0.2, period: 2.5, gamma: 3.3, direction: 90.0, components: 100, water_depth: 5.0}
/**/recorder:
  ros__parameters:
    clients: [controller, disturbance]
