# Station keeping only: the Udwadia-Kalaba controller and dp_pid in-process, and a controller of
# one's own over DDS, e.g. examples/byo_controller.py (it holds its first pose):
#   ship-sim benchmark benchmarks/station.yaml --out DIR --node controller=examples/byo_controller.py
# The conditions of benchmarks/controllers.yaml (docs/benchmark.md).
duration: 60.0
seeds: 2
seed: 1
corridor: 5.0
controllers: [udwadia_kalaba, dp_pid]
tasks:
  station: {scenario: station_keeping}   # hold the start pose after a kick
conditions:
  nominal: {}
  uncertain:
    plant: {mass_uncertainty: 0.2, force_uncertainty: 0.3, current_speed: 0.3, current_direction: 90.0}
    disturbance:
      wind: {enabled: true, speed: 8.0, direction: 45.0, gust_std: 1.0, gust_correlation_time: 10.0}
      waves: {mode: jonswap, height: 0.2, period: 2.5, gamma: 3.3, direction: 90.0, components: 100, water_depth: 5.0}
