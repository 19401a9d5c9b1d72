# The suite's default scenario, mirroring the source paper's Figure 12: two
# right-triangle obstacles above the base (upper left 0.6 m x 0.6 m, upper right) and a
# start A and goal B given as end-effector points whose two inverse-kinematics branches
# (planning.ik numbering: branch 1 with sin q2 > 0, branch 2 with sin q2 < 0; A1 -> B1
# and A2 -> B2 keep the elbow) all lie in the joint ranges and in free cells.
#
# Why it is as it is (the paper's coordinates are not available, so the scene was tuned
# on ffsr_default, the suite's robot, until the paper's qualitative results hold; the
# tests in test/test_planners.py assert each of them on this file):
# - A sits under the upper-left triangle, B right of the base below the upper-right
#   one: from A to B joint 1 turns by ~1.6 rad (branch 1) or ~1.1 rad (branch 2), far
#   enough that where the arm is folded matters. The triangles' C-obstacles lie beside
#   both branches' direct routes (the shortest paths touch them), so the potential
#   fields' repulsion shapes their paths, and every A and B branch keeps > 0.2 rad of
#   clearance, so no goal sits inside the repulsive range.
# - Hot and cold zones: |J_bw| is largest with the arm stretched (q2 near 0 or 2 pi) and
#   smallest folded (q2 near pi). Branch 2 (q2 ~ 4.5-5.2) runs nearer the stretched
#   arm than branch 1 does: it is the branch through the hot zone, with the higher Eva
#   for every planner.
# - hybrid_apf's coupling potential bends its path towards the folded arm: lower Eva
#   than liu_apf and a slightly longer joint path (the end-effector path, closer to the
#   base when the arm is folded, comes out about as long or shorter: the paper's path in
#   metres is likely Cartesian, its robot's hot zone may lie the other way).
# - min_disturbance folds the arm before swinging joint 1 on branch 1 (a long detour in
#   joint space that rotates the base less), which no isotropic map can price.
# - The upper-right triangle is 0.38 m: larger ones, placed where they shape the
#   paths, cut off one of B's branches or trap a potential field near B.
# - samples_per_cell: conservative, so that a free cell is provably free for every
#   configuration inside it: paths that hug the C-obstacles (shortest, hybrid_optimal)
#   stay collision-free under a dense check against the polygons, not only on the grid.
name: default
robot: ffsr_default
base:
  pose: [0.0, 0.0, 0.0]         # base CoM x, y (m) and attitude (rad) at the start
  mode: free_floating           # fixed | free_floating
grid:
  resolution: 0.01              # rad; ranges default to the robot's joint limits
obstacles:
  - id: upper_left              # right angle at (-1.29, 2.78), legs 0.6 m
    polygon: [[-1.29, 2.78], [-0.69, 2.78], [-1.29, 3.38]]
  - id: upper_right             # right angle at (1.73, 2.89), legs 0.38 m
    polygon: [[1.35, 2.89], [1.73, 2.89], [1.73, 3.27]]
start: {point: [-1.63, 2.35]}   # A
goal: {point: [0.83, 2.23]}     # B
maps:
  factor: joint_to_base_rotational
  scalar: sigma_max
  samples_per_cell: conservative
  coupling_weight: 1.0
  clearance_weight: 0.0
