# Something the robot learned the hard way, at the contact point in map.
uint8 BUMPER=0
uint8 MOTOR_CURRENT=1
uint8 WHEEL_SLIP=2
std_msgs/Header header
uint8 kind
geometry_msgs/Point position
float32 magnitude
