# A circle of 30 m radius, x^2 + y^2 - 900 = 0 (NED, m), sailed at 1 m/s by the
# Udwadia-Kalaba controller's path group with roll held at zero: the nominal plant, no
# environment.  direction +1: along (f_y, -f_x) = (2y, -2x), anticlockwise seen from above
# (a port turn, r = -U / R = -0.0333 rad/s).  Starts on the circle at x = 30, y = 0 heading
# west (psi = -pi/2) along the tangent, at u = U and r = -U / R.  The same task for the
# baselines: circle_los_pid, circle_los_ismc, circle_backstepping (docs/controller.md).
/**/plant:
  ros__parameters:
    dt: 0.01
    duration: 60.0
    required_inputs: [control]
    initial_pose: [30.0, 0.0, 0.0, 0.0, 0.0, -1.5707963267948966]
    initial_velocity: [1.0, 0.0, 0.0, 0.0, 0.0, -0.03333333333333333]
    mass_uncertainty: 0.0
    force_uncertainty: 0.0
/**/controller:
  ros__parameters:
    constraints:
      names: [roll]
      roll: {expression: "phi", alpha: 4.0, beta: 4.0}
    path:
      curve: "x**2 + y**2 - 900.0"
      speed: 1.0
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
