# Stereo terrain cells in the map frame from one eye cycle.
# Cell (i) has centre (x[i], y[i]) on a grid of `resolution` metres.
uint8 GROUND=0
uint8 OBSTACLE=1
# Something stands there, seen beyond the range where stereo places it to within
# about a cell: the controllers keep clear of it, the planner may plan past it.
uint8 FAR_OBSTACLE=2
std_msgs/Header header
string pair
float32 resolution
geometry_msgs/Pose robot_pose
float32[] x
float32[] y
float32[] height
float32[] confidence
uint8[] kind
