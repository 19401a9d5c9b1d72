# The scene as the global camera sees it: every obstacle polygon at header.stamp.
std_msgs/Header header
ffsr_msgs/Obstacle[] obstacles
