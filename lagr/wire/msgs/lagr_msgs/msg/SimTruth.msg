# Ground truth of the simulated vehicle, for evaluation only: no host may
# subscribe to it. Pose of base_link in map.
std_msgs/Header header
float64 x
float64 y
float64 yaw
float64 v
float64 omega
bool in_contact
bool bumper
uint32 collisions
float64[] contact_x
float64[] contact_y
float64 left_wheel_speed
float64 right_wheel_speed
float64 left_current
float64 right_current
string ground
bool watchdog_fault
float64 real_time_factor
