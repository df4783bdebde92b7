# The paper's Fig. 2 case (sec. 5, its comparison with ref. [37]) as a benchmark task: yaw held at
# zero from the paper's initial conditions (sec. 6.1: x = 3.0950 m, y = 9 m, phi = theta = psi = 0,
# at rest; z = 0 is the equilibrium draught), nominal and with dM 20 %, dQ 30 % (the benchmark's
# uncertain condition).  The paper gives Fig. 2 no path, only "an orientation yaw of zero degrees";
# the backstepping stand-in for [37] follows a path, so the ship sails north along the line through
# its start, y = 9 m, at 1 m/s: the line's tangent is north, so its heading constraint is psi = 0.
# 3-DOF: the 6-DOF catamaran with roll held at zero (the roll constraint, or the baselines' roll
# PD); heave and pitch are left free and stay small (docs/benchmark.md measures them: heave_max,
# pitch_max in rows.parquet).  Used by benchmarks/controllers.yaml (task fig2).
/**/plant:
  ros__parameters:
    dt: 0.01
    duration: 60.0
    required_inputs: [control]
    initial_pose: [3.095, 9.0, 0.0, 0.0, 0.0, 0.0]
    initial_velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    mass_uncertainty: 0.0
    force_uncertainty: 0.0
/**/controller:
  ros__parameters:
    constraints:
      names: [roll]
      roll: {expression: "phi", alpha: 4.0, beta: 4.0}
    path:
      curve: "y - 9.0"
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
