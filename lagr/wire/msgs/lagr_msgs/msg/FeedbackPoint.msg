# A small intraversable point the feedback part put into the map.
std_msgs/Header header
geometry_msgs/Point position
float32 radius
float32 plan_direction
