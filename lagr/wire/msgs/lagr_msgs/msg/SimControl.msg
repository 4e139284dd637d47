# Operator inputs of the simulated vehicle (what the radio and the e-stop
# button would do on the real one): the vehicle reports them on CAN.
std_msgs/Header header
bool estop
bool rc_active
float32 rc_left_speed
float32 rc_right_speed
