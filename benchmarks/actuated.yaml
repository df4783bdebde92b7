# The actuated subset of benchmarks/controllers.yaml: the same river bend, ship and conditions,
# but through the catamaran's real actuators (two propellers with rudders, a bow tunnel thruster,
# two roll fins: ship_plant/config/catamaran_actuators.yaml) instead of the ideal 6-DOF wrench.
# The Udwadia-Kalaba controller solves the fundamental equation for the actuator forces
# (actuation.mode constraints, roll last, as river_bend_actuated); a baseline allocates its
# wrench (mode generalised).  The engine steps the ideal wrench only, so every run goes over
# the DDS graph, scored from its bag, with the time in saturation (docs/benchmark.md).
#   ship-sim benchmark benchmarks/actuated.yaml --out DIR
duration: 20.0        # s of each run: a DDS run through the actuators runs at about 0.4x real time here
seeds: 1
seed: 1
corridor: 5.0
controllers: [udwadia_kalaba, los_pid, backstepping]
tasks:
  river_bend: {scenario: river_bend_nominal}   # y = 5 sin(pi x / 40) at 1.5 m/s
conditions:
  nominal: {actuators: true}
  uncertain:          # benchmarks/controllers.yaml's: dM 20 %, dQ 30 %, wind, waves, current
    actuators: true
    plant: {mass_uncertainty: 0.2, force_uncertainty: 0.3, current_speed: 0.3, current_direction: 90.0}
    disturbance:
      wind: {enabled: true, speed: 8.0, direction: 45.0, gust_std: 1.0, gust_correlation_time: 10.0}
      waves: {mode: jonswap, height: 0.2, period: 2.5, gamma: 3.3, direction: 90.0, components: 100, water_depth: 5.0}
