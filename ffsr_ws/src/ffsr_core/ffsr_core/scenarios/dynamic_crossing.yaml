# The default scene with debris that drifts into the arm's way while it executes its
# first plan: run_demo --dynamic (scripts/run_main.sh --dynamic) runs it through the
# executive (ffsr_nodes executive, /ffsr/reach_goal), which must replan round it.
#
# The first plan (hybrid_optimal, A1 -> B1, joints at 0.15 rad/s: about 11 s) swings the
# end effector from A over the base towards B, passing under the right triangle at about
# 80 % of the way (near (0.66, 2.85)). The debris, a 0.3 m square, comes in from the
# upper right, out of the arm's reach, and stops right there, 1.5-3 s after the
# execution started: the rest of the first plan would run into it, and the robot must
# go round (under it, the elbow folded) and still end at B with the base disturbed as
# little as the planner can.
extends: default
name: dynamic_crossing
crossing:
  planner: hybrid_optimal
  branches: [1, 1]               # A1 -> B1
  velocity_limit: 0.15           # rad/s, the planner's joint velocity limit for this run
  time_scale: 1.0                # the simulator in real time: replanning takes real time
  publish_period: 0.25           # s between the debris' positions sent to obstacle_input
  obstacle:                      # where the debris ends; keyframes offset it from there
    id: debris
    polygon: [[0.507, 2.699], [0.807, 2.699], [0.807, 2.999], [0.507, 2.999]]
  keyframes:                     # t: s since the first plan started executing
    - {t: 1.5, offset: [1.6, 0.8]}
    - {t: 3.0, offset: [0.0, 0.0]}
