# ffsr on a real ROS 2 Jazzy install (Ubuntu Noble). Build from the repository root:
#
#   docker build -f docker/Dockerfile -t ffsr:jazzy .
#   (or: docker compose -f docker/compose.yaml build)
#
# ros:jazzy is the ros-base image: rclpy, launch, ros2cli, rosbag2, common_interfaces,
# colcon, rosdep and a C/C++ toolchain.
FROM ros:jazzy

SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive \
    PIP_BREAK_SYSTEM_PACKAGES=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    RMW_IMPLEMENTATION=rmw_fastrtps_cpp

# The rosdep keys of the three package.xml files, as apt packages (the same set
# `rosdep install --from-paths /ws/src --ignore-src -y` resolves), plus the mcap
# storage plugin for `ros2 bag record -s mcap`.
RUN apt-get update && apt-get install -y --no-install-recommends \
      python3-numpy \
      python3-scipy \
      python3-yaml \
      python3-matplotlib \
      python3-pytest \
      python3-pip \
      python3-colcon-common-extensions \
      ros-jazzy-rclpy \
      ros-jazzy-rosidl-default-generators \
      ros-jazzy-rosidl-default-runtime \
      ros-jazzy-builtin-interfaces \
      ros-jazzy-rcl-interfaces \
      ros-jazzy-std-msgs \
      ros-jazzy-geometry-msgs \
      ros-jazzy-nav-msgs \
      ros-jazzy-trajectory-msgs \
      ros-jazzy-sensor-msgs \
      ros-jazzy-visualization-msgs \
      ros-jazzy-rmw-fastrtps-cpp \
      ros-jazzy-ros2bag \
      ros-jazzy-rosbag2-storage-mcap \
    && rm -rf /var/lib/apt/lists/*

# rosbags (pure Python; writes/reads rosbag2 bags) has no rosdep key: pip, pinned
# like the venv lock (requirements/ros-jazzy.txt).
RUN python3 -m pip install "rosbags==0.11.9"

WORKDIR /ws
COPY ffsr_ws/src /ws/src
RUN source /opt/ros/jazzy/setup.bash \
 && colcon build --event-handlers console_cohesion+ \
 && rm -rf /ws/build /ws/log

COPY docker/entrypoint.sh /ffsr_entrypoint.sh
RUN chmod 0755 /ffsr_entrypoint.sh
ENTRYPOINT ["/ffsr_entrypoint.sh"]
CMD ["bash"]
