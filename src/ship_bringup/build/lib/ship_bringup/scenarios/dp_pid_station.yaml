# Station keeping with the nonlinear MIMO PID baseline (Fossen 2021 eq. 15.82, dp_pid): from
# rest at the origin to hold x = 5 m, y = -3 m, psi = 0.5 rad on the nominal catamaran, no
# environment, roll held by the roll PD.  Gains from M and D at omega_n = 1 rad/s, zeta = 1
# (docs/controller.md); the set point low-passed with T_f = 5 s.
/**/plant:
  ros__parameters:
    dt: 0.01
    duration: 60.0
    required_inputs: [control]
    initial_pose: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    initial_velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    mass_uncertainty: 0.0
    force_uncertainty: 0.0
/**/controller:
  ros__parameters:
    baseline:
      law: dp_pid
      dp: {setpoint: [5.0, -3.0, 0.5], alpha: 1.0, beta: 2.0}
/**/recorder:
  ros__parameters:
    clients: [controller]
