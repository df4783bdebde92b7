# benchmarks/controllers.yaml with the automatic tune beside the rule (docs/benchmark.md#the-automatic-tune):
# every baseline also runs as "NAME (tuned)", at the best of a grid of bandwidth and damping factors on
# its tracking pairs, found on training seeds 1001 and 1002 of the uncertain river (never scored).
# Everything but the tune section is controllers.yaml's (tests/test_benchmark_tune.py checks it).
# 780 training runs of 30 s (30 grid points x 13 controller x task pairs x 2 seeds), and 143 more scored runs.
#   ship-sim benchmark benchmarks/controllers_tuned.yaml --out DIR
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
tune:
  controllers: [los_pid, los_ismc, backstepping, dp_pid]
  bandwidth: [0.5, 1.0, 2.0, 4.0, 8.0, 16.0]   # factors on omega_n of the law's tracking pairs (1: the
                               # rule); without a reach limit the largest of [0.5, 1, 2] and of [1, 2, 4]
                               # won for all 13 controller x task pairs
  damping: [0.5, 0.7, 1.0, 1.4, 2.0]   # factors on zeta
  seeds: [1001, 1002]          # training seeds of the uncertain river: never scored (1 .. 10 are)
  conditions: [uncertain]      # nominal has no seed: its one run is the scored one
  duration: 30.0               # s of a training run: its late quarter is 22.5-30 s
  objective: cross_track_late_rms   # mean over the training runs, m; a failed run counts failure_penalty
  failure_penalty: 1000.0      # and so does an infeasible run:
  max_beyond_reach: 0.0        # a training run whose ideal wrench is beyond the actuators' reach on surge,
                               # sway or yaw (catamaran_actuators.yaml at the task's speed) at any step is
                               # infeasible (docs/benchmark.md#the-actuators-reach)
