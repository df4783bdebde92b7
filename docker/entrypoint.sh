#!/usr/bin/env bash
# Source ROS and the workspace, then run the command (ship-sim by default, or one node).
set -e
source /opt/ros/jazzy/setup.bash
source /opt/ship_sil/ros2_ws/install/setup.bash
exec "$@"
