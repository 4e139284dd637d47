"""What the robot shows ROS 2 and takes from it: one table of topics, read by the bridge and its docs.

Names are relative to the node's namespace ``/<ns>`` unless they start with ``/``. ``FORWARDED`` topics are
the hosts' own CDR samples passed through untouched; ``DERIVED`` ones the bridge makes from the hosts'
messages; ``INPUTS`` come from ROS 2 and go to the robot after their checks (:mod:`ros2_bridge.inputs`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from lagr.wire.keys import PAIRS, Keys


@dataclass(frozen=True)
class Topic:
    ros_name: str
    typename: str
    source: str  # where it comes from or goes to, for people
    reliable: bool = True
    key: Callable[[Keys], str] | None = None  # the robot's key a forwarded topic or an input is on


FORWARDED = (
    Topic("odom", "nav_msgs/msg/Odometry", "<ns>/lowlevel/odom", key=Keys.odom),
    Topic("imu", "sensor_msgs/msg/Imu", "<ns>/lowlevel/imu", key=Keys.imu),
    Topic("gps/fix", "sensor_msgs/msg/NavSatFix", "<ns>/lowlevel/gps", key=Keys.gps),
    Topic("map", "nav_msgs/msg/OccupancyGrid", "<ns>/planner/map", key=Keys.map),
    Topic("plan", "nav_msgs/msg/Path", "<ns>/planner/path", key=Keys.path),
    Topic("cmd", "geometry_msgs/msg/TwistStamped", "<ns>/planner/cmd (read-only)", key=Keys.cmd),
)

TF = Topic("/tf", "tf2_msgs/msg/TFMessage", "map → odom → base_link from <ns>/lowlevel/odom; camera mounts")
MARKERS = Topic("markers", "visualization_msgs/msg/MarkerArray",
                "<ns>/planner/votes, <ns>/planner/feedback, <ns>/lowlevel/hazard")


def image(pair: str) -> Topic:
    return Topic(f"eye/{pair}/image_raw", "sensor_msgs/msg/Image",
                 f"left camera of <ns>/sim/camera/{pair}/stereo", reliable=False)


def camera_info(pair: str) -> Topic:
    return Topic(f"eye/{pair}/camera_info", "sensor_msgs/msg/CameraInfo",
                 f"left camera of <ns>/sim/camera/{pair}/stereo", reliable=False)


DIAGNOSTICS = Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray",
                    "every host's <ns>/<host>/status, read through lagr/wire/status.py (rqt_robot_monitor)")
DERIVED = (TF, MARKERS, DIAGNOSTICS, *[t for pair in PAIRS for t in (image(pair), camera_info(pair))])

GOAL = Topic("goal_pose", "geometry_msgs/msg/PoseStamped", "becomes the mission's goal on <ns>/goal", key=Keys.goal)
TELEOP = Topic("cmd_vel", "geometry_msgs/msg/Twist",
               "with --teleop: <ns>/planner/cmd, through the low-level host's limits and watchdog", key=Keys.cmd)
INPUTS = (GOAL, TELEOP)
