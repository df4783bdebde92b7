# Station keeping with the Udwadia-Kalaba controller: hold the start pose x = y = 0, psi = 0
# after a kick (0.5 m/s surge, 0.3 m/s sway, 0.02 rad/s yaw at t = 0) on the nominal catamaran,
# no environment, through holonomic constraints on x, y and psi (critically damped,
# w = 1 rad/s) and roll held at zero.  The benchmark's station task (benchmarks/controllers.yaml):
# the baseline side is dp_pid (its set point the start pose), and a controller of one's own
# that holds its first pose (examples/byo_controller.py) does the same task.
/**/plant:
  ros__parameters:
    dt: 0.01
    duration: 60.0
    required_inputs: [control]
    initial_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    initial_velocity: [0.5, 0.3, 0.0, 0.0, 0.0, 0.02]
    mass_uncertainty: 0.0
    force_uncertainty: 0.0
/**/controller:
  ros__parameters:
    constraints:
      names: [north, east, heading, roll]
      north: {expression: "x", alpha: 1.0, beta: 2.0}
      east: {expression: "y", alpha: 1.0, beta: 2.0}
      heading: {expression: "psi", alpha: 1.0, beta: 2.0}
      roll: {expression: "phi", alpha: 4.0, beta: 4.0}
    compensation:
      enabled: false
/**/recorder:
  ros__parameters:
    clients: [controller]
