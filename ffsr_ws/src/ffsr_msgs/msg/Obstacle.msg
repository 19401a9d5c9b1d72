# One workspace obstacle: a simple polygon in the frame of the enclosing
# ObstacleArray's header (the inertial frame, "world"), metres.
# Either orientation is accepted; the polygon is closed implicitly.
string id
geometry_msgs/Polygon polygon
