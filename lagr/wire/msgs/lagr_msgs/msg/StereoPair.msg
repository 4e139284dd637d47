# Both rectified images of one stereo pair, taken at the same instant, with
# their calibration. header.stamp is the exposure time; header.frame_id names
# the pair ("left" or "right").
std_msgs/Header header
sensor_msgs/Image left
sensor_msgs/Image right
sensor_msgs/CameraInfo left_info
sensor_msgs/CameraInfo right_info
# Pose of the left camera's optical frame in base_link (REP-103 optical axes).
geometry_msgs/Pose left_in_base
float64 baseline_m
