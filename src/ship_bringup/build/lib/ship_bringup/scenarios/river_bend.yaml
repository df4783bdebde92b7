# A river bend: sail its sinusoidal centreline y = 5 sin(pi x / 40) (NED, m: 5 m amplitude,
# 80 m wavelength, least radius of curvature 32.4 m) upstream at 1.5 m/s against a 0.8 m/s
# current flowing to 180 deg (south), with the wind and sea of paper_uncertain_compensated,
# on the actual catamaran (deltaM 20 %, deltaQ 30 %), Q^u on.  The controller knows neither
# the current nor the model error.  Starts on the centreline at x = y = 0 (where it is
# straight: r = 0), heading along the tangent (1, 0.3927)/|.| = 0.3742 rad, at 1.5 m/s.
# What Q^c has to give is the nominal hull's own resistance (catamaran.yaml damping): in surge
# d1 u + q1 u^2 = 42.3 * 1.5 + 158.2 * 1.5^2 = 63 + 356 = 0.42 kN; in yaw, at the bend's
# greatest turn rate r = U kappa = 0.046 rad/s, N_r r + N_rr r^2 = 280879 * 0.0463 +
# 4.363e6 * 0.0463^2 = 13.0 + 9.3 = 22.3 kN m (a 15 m radius bend would ask 28.1 + 43.6 =
# 71.7 kN m).  The current raises the water speed to 2.3 m/s and Q^u carries the difference
# the controller does not know.
/**/plant:
  ros__parameters:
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
