#!/usr/bin/env bash
# Source ROS and the workspace, then become the program with `exec`: the process docker
# signals (SIGTERM on `docker stop`, passed on by the init process of `init: true` or
# `docker run --init`) is then ship-sim or the node itself, which stops in order and closes
# its bag.  Never `ros2 run`: it starts the node as a child and does not pass SIGTERM on.
#   ship-sim ARGS...       `run` without --out writes runs/<scenario>-<time>/ under the
#                          working directory /opt/ship_sil: a new folder per run, in the volume
#   plant_node | controller_node | disturbance_node | recorder_node  [ARGS...]
#                          one node; the recorder, unless given output_dir, writes
#                          runs/$SHIP_RUN_NAME/bag, by default runs/compose-<UTC time>/bag
#   anything else          run as given (bash, pytest ...)
set -e
# The setup files can be replaced only so that the test can run this script without ROS.
source "${SHIP_ROS_SETUP:-/opt/ros/jazzy/setup.bash}"
source "${SHIP_WORKSPACE_SETUP:-/opt/ship_sil/ros2_ws/install/setup.bash}"
RUNS_DIR=/opt/ship_sil/runs

if [ "$#" -eq 0 ]; then
  echo "entrypoint: no command (ship-sim ARGS, a node name, or a program)" >&2
  exit 2
fi
program="$1"
shift
case "$program" in
  ship-sim) exec python3 -m ship_bringup.cli "$@" ;;
  plant_node) exec python3 -m ship_plant.plant_node "$@" ;;
  controller_node) exec python3 -m ship_controller.controller_node "$@" ;;
  disturbance_node) exec python3 -m ship_disturbance.disturbance_node "$@" ;;
  recorder_node)
    # A bag is never overwritten (the recorder refuses an existing folder): each start
    # gets a folder of its own unless the command names one.
    given=""
    for arg in "$@"; do
      case "$arg" in output_dir:=*) given=1 ;; esac
    done
    if [ -z "$given" ]; then
      run_name="${SHIP_RUN_NAME:-compose-$(date -u +%Y%m%d-%H%M%S)}"
      set -- "$@" --ros-args -p "output_dir:=$RUNS_DIR/$run_name/bag"
    fi
    exec python3 -m ship_recorder.recorder_node "$@"
    ;;
  *) exec "$program" "$@" ;;
esac
