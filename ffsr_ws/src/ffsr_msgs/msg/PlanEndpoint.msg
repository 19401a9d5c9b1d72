# A start or goal of a planning request: the scenario's own, joint angles, or an
# end-effector point.
uint8 SCENARIO=0
uint8 JOINTS=1
uint8 POINT=2
uint8 kind 0
# JOINTS: one angle per joint, rad.
float64[] joints
# POINT: end-effector position in the inertial frame, m (z is ignored).
geometry_msgs/Point point
# POINT (or SCENARIO when the scenario gives a point): inverse-kinematics branch
# index, or -1 for "best of all branches".
int32 branch -1
