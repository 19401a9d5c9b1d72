# What the map server built; published latched beside the three OccupancyGrid layers.
std_msgs/Header header
# Incremented on every rebuild; the layers of one build share it in their
# header.frame_id suffix and here. It counts from 1 in each map-server run: with
# session_id it names one build across restarts.
uint32 map_id
# The map-server run that built them: random (12 hex digits), fixed at its start.
string session_id
string robot
# Coupling factor (joint_to_base_rotational, ...) and its scalar (sigma_max, sigma_min, ...).
string factor
string scalar
# Normalisation of the coupling layer: value = (raw - coupling_min) / (coupling_max - coupling_min).
float64 coupling_min
float64 coupling_max
float64 coupling_weight
# Obstructed cells are forbidden (+inf in the hybrid layer), so this is +inf.
float64 obstruction_weight
float64 clearance_weight
# Clearance (rad) at which the hybrid map's clearance term reaches 0.
float64 clearance_range
string base_mode
# Obstruction sampling policy: "1", "4", "9" or "conservative".
string samples_per_cell
# Link bodies in the obstruction map: rectangle (their width) or segment.
string link_geometry
# Base pose at the start configuration (x, y, theta), m and rad.
float64[3] base_pose
# The configuration (rad) at which base_pose holds; with it base_pose fixes the
# system CoM of the free-floating maps.
float64[] reference_q
# Per joint: lower bound, resolution (rad) and whether the axis wraps.
float64[] joint_lower
float64[] joint_upper
float64[] resolution
bool[] periodic
# The OccupancyGrid layers are 2-D (joint 1 along x, joint 2 along y). For more joints they
# are the slice through one cell of each of joints 3..n, the cell holding the scenario's
# start configuration; these are those cells' centre angles (rad, n - 2 values; empty for
# two joints). /ffsr/map/layers holds every cell.
float64[] slice_joints
uint32 obstructed_cells
float64 build_time
# The obstacles (inertial frame "world", m) this build used.
ffsr_msgs/Obstacle[] obstacles
