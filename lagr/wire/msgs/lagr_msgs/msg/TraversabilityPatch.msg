# Colour-based traversability cells in the map frame from one eye cycle.
# cost is 0 (surely traversable) .. 1 (surely not).
std_msgs/Header header
string pair
float32 resolution
geometry_msgs/Pose robot_pose
float32[] x
float32[] y
float32[] cost
float32[] confidence
