# Each node of the graph in its own container, on one DDS domain.  Never run here (no
# Docker engine on the project's machines).  From the repository root:
#   docker compose -f docker/compose.yaml up --build --abort-on-container-exit
# The plant ends the run after the scenario's duration; the recorder writes its bag to
# ./runs/compose-<UTC time>/bag (a new folder each time; SHIP_RUN_NAME=name sets it).
# Every service runs under an init process (init: true) and its command goes through
# docker/entrypoint.sh, which execs the node (never `ros2 run`): `docker compose stop`
# reaches the nodes themselves, which finish in order and close the bag.
x-node: &node
  build: {context: .., dockerfile: docker/Dockerfile}
  image: ship-sil
  init: true
  environment:
    ROS_DOMAIN_ID: "42"
    ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET  # between containers, not only localhost
    SHIP_RUN_NAME: ${SHIP_RUN_NAME:-}      # empty: the entrypoint names the folder by time
  volumes: ["../runs:/opt/ship_sil/runs"]
  stop_signal: SIGINT                       # nodes shut down in order on SIGINT
  stop_grace_period: 15s

x-scenario: &scenario
  /opt/ship_sil/ros2_ws/install/ship_bringup/share/ship_bringup/scenarios/paper_uncertain_compensated.yaml

services:
  recorder:
    <<: *node
    command: [recorder_node, --ros-args, -r, "__ns:=/ship", --params-file, *scenario]
  disturbance:
    <<: *node
    command: [disturbance_node, --ros-args, -r, "__ns:=/ship", --params-file, *scenario]
  controller:
    <<: *node
    command: [controller_node, --ros-args, -r, "__ns:=/ship", --params-file, *scenario]
  plant:
    <<: *node
    depends_on: [recorder, disturbance, controller]
    command: [plant_node, --ros-args, -r, "__ns:=/ship", --params-file, *scenario, -p, "observers:=1"]
