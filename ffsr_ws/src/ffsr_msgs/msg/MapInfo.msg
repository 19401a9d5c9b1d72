# What the map server built; published latched beside the three OccupancyGrid layers.
std_msgs/Header header
# Incremented on every rebuild; the layers of one build share it in their
# header.frame_id suffix and here.
uint32 map_id
string robot
# Coupling factor (joint_to_base_rotational, ...) and its scalar (sigma_max, sigma_min, ...).
string factor
string scalar
# Normalisation of the coupling layer: value = (raw - coupling_min) / (coupling_max - coupling_min).
float64 coupling_min
float64 coupling_max
float64 coupling_weight
float64 obstruction_weight
float64 clearance_weight
string base_mode
string samples_per_cell
# Base pose at the start configuration (x, y, theta), m and rad.
float64[3] base_pose
# Per joint: lower bound, resolution (rad) and whether the axis wraps.
float64[] joint_lower
float64[] joint_upper
float64[] resolution
bool[] periodic
uint32 obstructed_cells
float64 build_time
