"""What ROS 2 may send the robot, checked like any other input: a goal pose, and teleop velocities.

A goal must be finite, in a frame that is the map's (``map``, or ``odom`` which coincides with it) and inside
the planner's map (``--map-size``, centred on the origin). A teleop twist must be finite; its speed and yaw
rate are clamped to the vehicle profile's limits. A refused input raises :class:`InputRefused` with its kind,
which the bridge counts and logs once per kind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from lagr.vehicle.vehicle_profile import VehicleProfile

MAP_FRAMES = ("map", "odom")


class InputRefused(ValueError):
    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


def checked_goal(pose: Any, map_size_m: float) -> tuple[float, float]:
    """(x, y) of a ``geometry_msgs/PoseStamped`` goal, or :class:`InputRefused`."""
    x, y = pose.pose.position.x, pose.pose.position.y
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputRefused("goal_not_finite", f"goal ({x}, {y}) is not a number")
    if pose.header.frame_id not in MAP_FRAMES:
        raise InputRefused("goal_unknown_frame",
                           f"goal in frame {pose.header.frame_id!r}; send it in {' or '.join(MAP_FRAMES)}")
    half = map_size_m / 2
    if abs(x) >= half or abs(y) >= half:
        raise InputRefused("goal_outside_map", f"goal ({x:.2f}, {y:.2f}) is outside the map (±{half:g} m)")
    return x, y


@dataclass(frozen=True)
class Teleop:
    """A teleop twist after the vehicle's limits: forward speed (m/s), yaw rate (rad/s), whether clamped."""

    speed: float
    yaw_rate: float
    clamped: bool


def checked_twist(twist: Any, vehicle: VehicleProfile) -> Teleop:
    """A ``geometry_msgs/Twist`` clamped to the vehicle's top speed and yaw rate, or :class:`InputRefused`."""
    speed, yaw_rate = twist.linear.x, twist.angular.z
    if not all(math.isfinite(v) for v in (speed, yaw_rate, twist.linear.y, twist.linear.z)):
        raise InputRefused("teleop_not_finite", "teleop twist is not a number")
    top, turn = vehicle.top_speed_mps, vehicle.max_yaw_rate_rps
    limited = (min(max(speed, -top), top), min(max(yaw_rate, -turn), turn))
    return Teleop(*limited, clamped=limited != (speed, yaw_rate))
