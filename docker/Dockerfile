# The ship SIL workspace on the official ROS 2 Jazzy image, built the ROS way with colcon.
#   docker build -f docker/Dockerfile -t ship-sil .        (from the repository root)
#   docker run --rm -v "$PWD/runs:/runs" ship-sil          (the paper's compensated scenario)
# Written and kept in step with CI, but not run here: the project's machines have no
# Docker engine.  What it runs is tested: scripts/build_workspace.sh is the build CI runs.
FROM ros:jazzy

# rclpy, the message packages and colcon come with the image; the Python libraries from
# Ubuntu, rosbags (no Debian package) from PyPI at the version requirements.txt pins.
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      python3-numpy python3-scipy python3-sympy python3-matplotlib python3-yaml \
      python3-pip python3-pytest python3-hypothesis \
 && rm -rf /var/lib/apt/lists/* \
 && pip3 install --no-cache-dir --break-system-packages rosbags==0.11.9

WORKDIR /opt/ship_sil
COPY . .
RUN bash -c "source /opt/ros/jazzy/setup.bash && scripts/build_workspace.sh"

ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["ros2", "run", "ship_bringup", "ship-sim", "run", "paper_uncertain_compensated", "--out", "/runs/paper_uncertain_compensated"]
