# circle_nominal's task for a baseline: adaptive LOS + integral sliding-mode heading autopilot, surge PI, roll PD (sliding_mode).
# The runner starts ship_controller.baseline_controller_node as the controller (the `baseline`
# group); its gains follow from the catamaran's matrices and the path group below (docs/controller.md).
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
    baseline:
      law: los_ismc
      roll_alpha: 4.0
      roll_beta: 4.0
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
/**/recorder:
  ros__parameters:
    clients: [controller]
