# The suite's default scenario, mirroring the source paper's Figure 12: two
# right-triangle obstacles above the base (upper left 0.6 m x 0.6 m, upper right) and a
# start A and goal B given as end-effector points whose two inverse-kinematics branches
# (elbow one way, A1/B1, or the other, A2/B2) all lie in the joint ranges and are free.
name: default
robot: ffsr_default
base:
  pose: [0.0, 0.0, 0.0]         # base CoM x, y (m) and attitude (rad) at the start
  mode: free_floating           # fixed | free_floating
grid:
  resolution: 0.01              # rad; ranges default to the robot's joint limits
obstacles:
  - id: upper_left
    polygon: [[-1.2, 2.9], [-0.6, 2.9], [-1.2, 3.5]]
  - id: upper_right
    polygon: [[0.6, 2.9], [1.2, 2.9], [1.2, 3.5]]
start: {point: [-1.2, 2.6]}
goal: {point: [1.2, 2.6]}
maps:
  factor: joint_to_base_rotational
  scalar: sigma_max
  samples_per_cell: 9
  coupling_weight: 1.0
  clearance_weight: 0.0
