# A successful plan as the planner publishes it (latched), so that bags and the
# simulator receive the trajectory together with what it was planned for.
std_msgs/Header header
string plan_id
# MapInfo.map_id and session_id of the maps it was planned on.
uint32 map_id
string map_session_id
string planner
int32 start_branch
int32 goal_branch
trajectory_msgs/JointTrajectory trajectory
# The start state to execute it from: base pose x0, y0 (m), theta0 (rad) at the first
# point, frame world (the maps' free-floating convention, PlanPath's start_base_pose).
float64[3] start_base_pose
# Where the end effector must end (m, frame world), and the final base attitude asked
# for (rad) when has_goal_base_attitude.
geometry_msgs/Point goal_point
bool has_goal_base_attitude
float64 goal_base_attitude
# Metrics predicted offline by ffsr_core for this trajectory.
ffsr_msgs/PathMetrics metrics
builtin_interfaces/Duration planning_time
# Whether an executor following /ffsr/plan (the simulator) should execute it: false for a
# plan whose client executes it itself (ComputePlan's execute_published false).
bool execute true
# A replan: the plan_id of the plan this one continues, and that plan's trajectory time
# (s) at which this one takes over, its start state being that plan's there ("" and 0:
# a plan of its own).
string continues_plan_id
float64 handover_time
