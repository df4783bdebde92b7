# The ship SIL workspace on the official ROS 2 Jazzy image, built the ROS way with colcon.
#   docker build -f docker/Dockerfile -t ship-sil .        (from the repository root)
#   docker run --rm --init -v "$PWD/runs:/opt/ship_sil/runs" ship-sil
#       the paper's compensated scenario, into runs/paper_uncertain_compensated-<time>/
#   docker run --rm --init -v "$PWD/runs:/opt/ship_sil/runs" ship-sil ship-sim run river_wind_waves
# `docker stop` (SIGTERM) ends a run in order and leaves a readable bag; give it time to,
# e.g. `docker stop -t 30`.  --init makes PID 1 a real init that passes SIGTERM on and
# reaps the nodes' processes.
# Written and kept in step with CI, but never built or run here: the project's machines
# have no Docker engine.  What it runs is tested: scripts/build_workspace.sh is the build
# CI runs, and src/ship_bringup/test/test_docker_files.py checks these files and runs the
# entrypoint.
FROM ros:jazzy

# rclpy, the message packages and colcon come with the image; the Python libraries from
# Ubuntu (the python3-* rosdep keys of the package.xml files), and from PyPI at the versions
# requirements.txt pins: rosbags (its key python3-rosbags-pip is a pip key), and mcap, daqp
# the sweep's dask, distributed and pyarrow, and the live view's foxglove-sdk (no Debian
# package, no rosdep key).
# Noble's python3-sympy is older than 1.13: the controller's code generation works with it
# (ship_controller.constraints.make_printer).  The versions these apt packages give on
# ros:jazzy (Ubuntu 24.04 noble, from its package lists; not read from here, where no Ubuntu
# archive is reachable): tests/test_docker_versions.py builds a venv of them, with the pip
# pins below, and runs the image's default command in it.
# noble-versions: numpy==1.26.4 scipy==1.11.4 sympy==1.12 matplotlib==3.6.3 numba==0.59.0 PyYAML==6.0.1 setproctitle==1.3.3 pymap3d==3.0.1
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      python3-numpy python3-numba python3-scipy python3-sympy python3-matplotlib python3-yaml \
      python3-setproctitle python3-pymap3d \
      python3-pip python3-pytest python3-hypothesis \
 && rm -rf /var/lib/apt/lists/* \
 && pip3 install --no-cache-dir --break-system-packages rosbags==0.11.9 mcap==1.6.0 daqp==0.11.0 \
      dask==2026.11.0 distributed==2026.11.0 pyarrow==26.0.1 foxglove-sdk==0.30.3

WORKDIR /opt/ship_sil
COPY . .
RUN bash -c "source /opt/ros/jazzy/setup.bash && scripts/build_workspace.sh"
# The kernels compiled into the image (numba's cache beside the installed modules, the
# generated constraint kernels in /root/.cache/ship_sil): each `docker run` is a new
# container, which would otherwise compile them at every start (about a minute on 2 cores).
RUN bash -c "source /opt/ros/jazzy/setup.bash && source ros2_ws/install/setup.bash \
      && python3 scripts/compile_kernels.py"

ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# ship-sim run writes runs/<scenario>-<time>/ under the working directory: a new folder
# for each run, all in this volume.
VOLUME /opt/ship_sil/runs
COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["ship-sim", "run", "paper_uncertain_compensated"]
