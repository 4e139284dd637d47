"""``lagr ros2``: the robot as a ROS 2 node on rmw_zenoh's wire, beside the hosts (imports ``lagr`` only)."""
