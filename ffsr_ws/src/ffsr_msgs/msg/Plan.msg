# A successful plan as the planner publishes it (latched), so that bags and the
# simulator receive the trajectory together with what it was planned for.
std_msgs/Header header
string plan_id
string planner
int32 start_branch
int32 goal_branch
trajectory_msgs/JointTrajectory trajectory
# Metrics predicted offline by ffsr_core for this trajectory.
ffsr_msgs/PathMetrics metrics
builtin_interfaces/Duration planning_time
