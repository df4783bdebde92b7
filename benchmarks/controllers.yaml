# Is the Udwadia-Kalaba controller better than what a marine engineer would deploy, on the
# same ship in the same river?  `ship-sim benchmark benchmarks/controllers.yaml --out DIR`
# (docs/benchmark.md).  Every controller uses the nominal catamaran (catamaran.yaml); the
# plant of the uncertain condition is not it, and no controller knows the wind, the sea or
# the current.  Gains are each controller's own rule, fixed before any seed runs.
duration: 60.0        # s of each run (dt 0.01 s: the tasks' scenarios)
seeds: 10             # disturbance seeds of a condition with a disturbance (--seeds N)
seed: 1               # the first of them: seed, seed + 1, ...
corridor: 5.0         # m: a run farther than this from its path (or set point) has failed
controllers:
  - udwadia_kalaba    # the shipped controller: Q^c (path group or constraints) + Q^u (paper's gains)
  - los_pid           # adaptive LOS + PID heading autopilot, surge PI, roll PD
  - los_ismc          # adaptive LOS + integral SMC heading autopilot
  - backstepping      # adaptive backstepping, a stand-in for the paper's ref. [37]
  - dp_pid            # nonlinear MIMO PID: the baseline side of station keeping
tasks:                # each a scenario of the Udwadia-Kalaba controller: its start, path or set point
  parabola: {scenario: paper_path_sailing}     # y = x^2 from x = 3 at 1 m/s (the paper's curve)
  circle: {scenario: circle_nominal}           # R = 30 m at 1 m/s
  river_bend: {scenario: river_bend_nominal}   # y = 5 sin(pi x / 40) at 1.5 m/s
  station: {scenario: station_keeping}         # hold the start pose after a kick
  fig2: {scenario: paper_fig2.yaml}            # the paper's Fig. 2 case: yaw held at 0 from its start
conditions:
  nominal: {}         # the nominal ship, no environment: one run (nothing to seed)
  uncertain:          # paper_uncertain_compensated's river: dM 20 %, dQ 30 %, wind, waves, current
    plant: {mass_uncertainty: 0.2, force_uncertainty: 0.3, current_speed: 0.3, current_direction: 90.0}
    disturbance:
      wind: {enabled: true, speed: 8.0, direction: 45.0, gust_std: 1.0, gust_correlation_time: 10.0}
      waves: {mode: jonswap, height: 0.2, period: 2.5, gamma: 3.3, direction: 90.0, components: 100, water_depth: 5.0}
