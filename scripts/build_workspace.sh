#!/usr/bin/env bash
# Build ros2_ws with colcon: the one build script of CI (in the venv) and of docker/Dockerfile
# (on ros:jazzy).  Run it where `colcon` and rclpy are on PATH / importable.
#   scripts/build_workspace.sh [extra colcon build arguments]
set -euo pipefail
cd "$(dirname "$0")/../ros2_ws"
colcon build --base-paths src --event-handlers console_cohesion- "$@"
