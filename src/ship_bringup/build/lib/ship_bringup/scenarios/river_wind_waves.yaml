# A stronger river: 15 m/s gusty wind on the bow quarter, Hs 0.5 m irregular beam sea,
# 0.8 m/s current, the actual catamaran, compensated.
/**/plant:
  ros__parameters:
    dt: 0.01
    duration: 60.0
    required_inputs: [control, disturbance]
    initial_pose: [3.095, 9.0, 0.0, 0.0, 0.0, 0.0]
    mass_uncertainty: 0.2      # deltaM = 20 % of M (paper sec. 6.2)
    force_uncertainty: 0.3     # deltaQ = 30 % of the model forces Q (paper sec. 6.2)
    current_speed: 0.8         # m/s, the river's current (the controller does not know it)
    current_direction: 120.0   # deg, flowing towards
/**/controller:
  ros__parameters:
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
    seed: 2
    wind: {enabled: true, speed: 15.0, direction: 30.0, gust_std: 3.0, gust_correlation_time: 10.0}
    waves: {mode: jonswap, height: 0.5, period: 3.0, gamma: 3.3, direction: 100.0, components: 100, water_depth: 5.0}
/**/recorder:
  ros__parameters:
    clients: [controller, disturbance]
