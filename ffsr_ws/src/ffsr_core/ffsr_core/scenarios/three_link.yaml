# The suite's 3-link scenario: the ffsr_3link robot (three 1 m links on ffsr_default's
# base) in a scene like the default scenario's (two right-triangle obstacles above the
# base, a start A at the upper left and a goal B to the right, as end-effector points), on
# a 3-D joint grid of 0.05 rad cells (63 x 126 x 126 = 1.0 M cells). It runs the whole
# suite on three joints: maps, every planner, the simulator, the bag, the table and the
# figures (scripts/run_main.sh --scenario three_link).
#
# How it was chosen (on ffsr_3link, tuned until these hold on the motion the robot really
# executes; test/test_scenario.py asserts them):
# - Branches: a 3-link arm has a one-parameter family of solutions per elbow pattern of
#   (sin q2, sin q3); robot.ik numbers the patterns 1..4 (1: ++, 2: +-, 3: -+, 4: --) and
#   keeps one solution each. Start and goal were searched on a 0.1 m grid for points whose
#   branches 1 and 2 both lie in free cells (so the suite's pairings A1->B1 and A2->B2
#   apply), with clearance >= 0.13 rad at A and >= 0.4 rad at B (outside the potential
#   fields' repulsive range), and whose straight joint-space lines A1-B1 and A2-B2 are
#   obstructed (by about a third of their length, before the turn below): every planner
#   has to go round the C-obstacles.
# - Turned for the floating base, as default.yaml: the scene was laid out with the
#   default scenario's triangles, A at (-2.1, 2.6) and B at (0.5, 2.4), then turned as a
#   whole by 0.2 rad counter-clockwise about (0.0, 0.55) (about the virtual manipulator's
#   origin). Going from A to B the base turns counter-clockwise by about 0.15 rad, so B's
#   goal joints, solved for that attitude, have a smaller joint 1; unturned, branch 1 of B
#   left the joint range past a 0.15 rad turn. Turned, B1 and B2 exist for any final
#   attitude in [0, 0.25] rad.
# - samples_per_cell: conservative (a free cell is free for every configuration in it), as
#   in default.yaml, so paths that hug the C-obstacles stay free under the dense check.
# - resolution 0.05 rad: every planner answers a query in under 2 s (median) within
#   1.5 GB (ffsr_ws/bench/bench_three_link.py); 0.01 rad would be 125 times the cells.
name: three_link
robot: ffsr_3link
base:
  pose: [0.0, 0.0, 0.0]         # base CoM x, y (m) and attitude (rad) at the start
  mode: free_floating
grid:
  resolution: 0.05              # rad; ranges default to the robot's joint limits
obstacles:
  - id: upper_left              # default.yaml's upper-left triangle, turned by 0.2 rad
    polygon: [[-1.942, 2.502], [-1.402, 2.763], [-2.202, 3.042]]
  - id: upper_right             # default.yaml's upper-right triangle, turned by 0.2 rad
    polygon: [[-0.073, 3.461], [-0.478, 3.265], [0.124, 3.056]]
start: {point: [-2.465, 2.142]} # A
goal: {point: [0.122, 2.462]}   # B
maps:
  factor: joint_to_base_rotational
  scalar: sigma_max
  samples_per_cell: conservative
  coupling_weight: 1.0
  clearance_weight: 0.0
