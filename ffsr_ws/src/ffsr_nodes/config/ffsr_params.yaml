# Parameters of the ffsr suite's five nodes, for
#   ros2 launch ffsr_nodes ffsr_suite.launch.py [params_file:=<this file>]
#   ros2 run ffsr_nodes <node> --ros-args --params-file <this file>
# Every parameter is declared with a description and range: `ros2 param describe
# /<node> <name>`. Left out, a parameter keeps its default; the map server's and the
# simulator's defaults are the scenario's own values (robot, grid, base, maps options).

/**:
  ros__parameters:
    # A shipped scenario name (ffsr_core/scenarios) or a YAML path, for every node.
    scenario: default

obstacle_input:
  ros__parameters:
    publish_rate: 10.0            # Hz, while scripted obstacles move

# map_server defaults are the scenario's; to override, uncomment:
# map_server:
#   ros__parameters:
#     robot: ffsr_default         # preset name or YAML path
#     resolution: 0.01            # rad
#     factor: joint_to_base_rotational
#     scalar: sigma_max
#     coupling_weight: 1.0
#     clearance_weight: 0.0
#     clearance_range: 0.5        # rad
#     samples_per_cell: "9"       # a string: k^n for n joints ("1", "4", "9"; "8", "27") or conservative
#     link_geometry: rectangle
#     base_mode: free_floating
#     base_pose: [0.0, 0.0, 0.0]  # m, m, rad

planner:
  ros__parameters:
    default_planner: hybrid_apf
    velocity_limit: 0.5           # rad/s
    acceleration_limit: 1.0       # rad/s^2
    sample_time: 0.02             # s
    smoothing: 0.02               # rad

simulator:
  ros__parameters:
    time_scale: 1.0               # 1: real time; 20: twenty times faster
    publish_rate: 50.0            # Hz
    link_geometry: rectangle
    # A plan starts from its own start_base_pose, a trajectory sent directly on
    # /ffsr/execute_trajectory where the maps (MapInfo) put the base at its first point.

executive:
  ros__parameters:
    planning_budget: 2.0          # s per plan and replan on the move
    restart_budget: 10.0          # s per plan from where the robot stopped
    max_replans: 5
    handover_margin: 0.3          # s of wall clock beyond the budget before a hand-over
    link_geometry: rectangle
