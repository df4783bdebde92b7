#!/usr/bin/env bash
# colcon test over ros2_ws: each package's ROS-free tests in its test/ folder, the ROS way.
set -euo pipefail
cd "$(dirname "$0")/../ros2_ws"
colcon test --base-paths src --event-handlers console_cohesion- \
  --pytest-args -q -p no:cacheprovider
colcon test-result --verbose
