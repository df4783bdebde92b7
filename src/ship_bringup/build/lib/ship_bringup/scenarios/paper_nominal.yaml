# Paper Figs. 5-8: the nominal catamaran (no model error, no environment) under Q^c alone.
# From x = 3.0950, y = 9 (paper sec. 6.1; z = 0 is the equilibrium draught) onto y = x^2,
# roll held at zero.  Works as is with:
#   ros2 run ship_plant plant_node --ros-args -r __ns:=/ship --params-file paper_nominal.yaml
/**/plant:
  ros__parameters:
    dt: 0.01                   # s, 100 Hz: the control rate of the paper's loop
    duration: 60.0             # s simulated
    required_inputs: [control]
    initial_pose: [3.095, 9.0, 0.0, 0.0, 0.0, 0.0]
    mass_uncertainty: 0.0
    force_uncertainty: 0.0
/**/controller:
  ros__parameters:
    constraints:
      names: [roll, path]
      roll: {expression: "phi", alpha: 4.0, beta: 4.0}       # critically damped, w = 2 rad/s
      path: {expression: "x**2 - y", alpha: 1.0, beta: 2.0}  # critically damped, w = 1 rad/s
    compensation:
      enabled: false
/**/recorder:
  ros__parameters:
    clients: [controller]
