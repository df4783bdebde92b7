# Each node of the graph in its own container, on one DDS domain.  Not run here (no Docker
# engine on the project's machines).  From the repository root:
#   docker compose -f docker/compose.yaml up --build --abort-on-container-exit
# The plant ends the run after the scenario's duration; the bag lands in ./runs/compose/bag.
x-node: &node
  build: {context: .., dockerfile: docker/Dockerfile}
  image: ship-sil
  environment:
    ROS_DOMAIN_ID: "42"
    ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET  # between containers, not only localhost
  volumes: ["../runs:/runs"]
  stop_signal: SIGINT                       # nodes shut down in order on SIGINT
  stop_grace_period: 15s

x-scenario: &scenario
  /opt/ship_sil/src/ship_bringup/ship_bringup/scenarios/paper_uncertain_compensated.yaml

services:
  recorder:
    <<: *node
    command: [ros2, run, ship_bringup, recorder_node, --ros-args, -r, "__ns:=/ship",
              --params-file, *scenario, -p, "output_dir:=/runs/compose/bag"]
  disturbance:
    <<: *node
    command: [ros2, run, ship_disturbance, disturbance_node, --ros-args, -r, "__ns:=/ship",
              --params-file, *scenario]
  controller:
    <<: *node
    command: [ros2, run, ship_controller, controller_node, --ros-args, -r, "__ns:=/ship",
              --params-file, *scenario]
  plant:
    <<: *node
    depends_on: [recorder, disturbance, controller]
    command: [ros2, run, ship_plant, plant_node, --ros-args, -r, "__ns:=/ship",
              --params-file, *scenario, -p, "observers:=1"]
