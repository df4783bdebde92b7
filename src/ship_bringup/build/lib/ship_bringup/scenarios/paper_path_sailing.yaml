# Beyond the paper: sail the paper's parabola y = x^2 (nominal plant, no environment) at
# 1 m/s with roll held at zero, through the controller's `path` group (ship_controller.path):
#   path     x**2 - y = 0
#   heading  cos(psi) t_y - sin(psi) t_x = 0,  t = d (f_y, -f_x) / |grad f|  (no +-pi wrap)
#   speed    t . p_dot - U = 0                  (along the path)
# plus constraints.roll (phi = 0).  The paper's x = 3.095 is 0.024 m off the curve: the run
# starts on it, at x = 3, y = 9, heading along the tangent (1, 6)/sqrt(37) (direction -1:
# outwards, x growing; the curvature falls from 2/37^1.5 = 8.9e-3 1/m), moving at the set
# speed and turning at the tangent's rate r = U kappa = 8.886e-3 rad/s.  Then Q^c is what
# the hull needs (catamaran.yaml damping): 201 N of surge (its resistance at 1 m/s,
# d1 u + q1 u^2 = 42.3 + 158.2 N), 323 N of sway ((m + A11) u r) and 85 N m of roll to turn,
# and in yaw N_r r + N_rr r^2 = 2496 + 345 = 2841 N m less the 3993 N m the turn's slowing
# gives back (M66 r_dot, r_dot = U^2 dkappa/ds = -1.42e-3 rad/s^2): -1152 N m; peak |Q^c|
# 1.22e3, at the start.  Started at rest or 80 deg off the tangent the same gains ask for
# tens to hundreds of kN: start on the tangent.
/**/plant:
  ros__parameters:
    dt: 0.01
    duration: 60.0
    required_inputs: [control]
    initial_pose: [3.0, 9.0, 0.0, 0.0, 0.0, 1.4056476493802699]   # psi = atan2(6, 1)
    initial_velocity: [1.0, 0.0, 0.0, 0.0, 0.0, 0.00888643174623553]  # u = U, r = U kappa
    mass_uncertainty: 0.0
    force_uncertainty: 0.0
/**/controller:
  ros__parameters:
    constraints:
      names: [roll]
      roll: {expression: "phi", alpha: 4.0, beta: 4.0}       # critically damped, w = 2 rad/s
    path:
      curve: "x**2 - y"
      speed: 1.0               # m/s along the path
      direction: -1            # along -(f_y, -f_x) = (1, 2x)/|grad f|: x growing
      alpha: 1.0               # path: critically damped, w = 1 rad/s
      beta: 2.0
      heading_alpha: 1.0       # heading: critically damped, w = 1 rad/s
      heading_beta: 2.0
      speed_beta: 1.0          # speed: first order, 1 s
      speed_constraint: along_path
    compensation:
      enabled: false
/**/recorder:
  ros__parameters:
    clients: [controller]
