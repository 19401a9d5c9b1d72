# The ffsr ROS graph in containers, one node per service, plus a bag recorder.
# From the repository root, as the user who will own the bags:
#
#   mkdir -p docker/bags       (else the daemon creates it, owned by root)
#   FFSR_UID="$(id -u)" FFSR_GID="$(id -g)" docker compose -f docker/compose.yaml up --build
#   docker compose -f docker/compose.yaml down      (the recorder closes its bag on SIGINT)
#
# Bags land in docker/bags/ (mounted at /bags). Host networking and host IPC: the
# containers and the host share one DDS domain, and Fast DDS shared memory works
# between them (with network_mode host alone it drops messages); the image's user has
# the host user's UID (FFSR_UID/FFSR_GID, default 1000) for the same reason.
name: ffsr

# The one build of the one image all five services run.
x-ffsr-build: &ffsr-build
  context: ..
  dockerfile: docker/Dockerfile
  args:
    USER_UID: ${FFSR_UID:-1000}
    USER_GID: ${FFSR_GID:-1000}

x-ffsr-node: &ffsr-node
  image: ffsr:jazzy
  build: *ffsr-build
  network_mode: host
  ipc: host
  init: true
  stop_signal: SIGINT
  stop_grace_period: 15s
  environment:
    ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-42}
    RMW_IMPLEMENTATION: rmw_fastrtps_cpp
    ROS_AUTOMATIC_DISCOVERY_RANGE: ${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
    # tini (init: true) passes SIGINT to the whole process group, as Ctrl-C
    # would, so that `ros2 run` and the node it started both get it.
    TINI_KILL_PROCESS_GROUP: "1"
    PYTHONUNBUFFERED: "1"
    MPLBACKEND: Agg

services:
  obstacle_input:
    <<: *ffsr-node
    command: ["ros2", "run", "ffsr_nodes", "obstacle_input", "--ros-args", "--params-file",
              "/ws/install/ffsr_nodes/share/ffsr_nodes/config/ffsr_params.yaml"]

  map_server:
    <<: *ffsr-node
    command: ["ros2", "run", "ffsr_nodes", "map_server", "--ros-args", "--params-file",
              "/ws/install/ffsr_nodes/share/ffsr_nodes/config/ffsr_params.yaml"]
    depends_on: [obstacle_input]

  planner:
    <<: *ffsr-node
    command: ["ros2", "run", "ffsr_nodes", "planner", "--ros-args", "--params-file",
              "/ws/install/ffsr_nodes/share/ffsr_nodes/config/ffsr_params.yaml"]
    depends_on: [map_server]

  simulator:
    <<: *ffsr-node
    command: ["ros2", "run", "ffsr_nodes", "simulator", "--ros-args", "--params-file",
              "/ws/install/ffsr_nodes/share/ffsr_nodes/config/ffsr_params.yaml"]
    depends_on: [planner]

  executive:
    <<: *ffsr-node
    command: ["ros2", "run", "ffsr_nodes", "executive", "--ros-args", "--params-file",
              "/ws/install/ffsr_nodes/share/ffsr_nodes/config/ffsr_params.yaml"]
    depends_on: [simulator]

  recorder:
    <<: *ffsr-node
    volumes:
      - ./bags:/bags
    # Every topic and every service (the planner enables service introspection);
    # a new timestamped bag per start ("$$" is compose's escape of "$").
    command: ["bash", "-c",
              "exec ros2 bag record -s mcap --all-topics --all-services -o /bags/ffsr_$$(date +%Y%m%d_%H%M%S)"]
