"""``/tf`` from the robot's own messages: ``map → odom → base_link`` and the camera mounts.

The low-level host's odometry is already in ``map`` (its EKF fuses GPS), so ``map → odom`` is the identity
and ``odom → base_link`` is the odometry's pose. Each stereo pair's message carries the left camera's pose in
``base_link``: ``base_link → <pair>_left_optical``, sent with each of its images.
"""

from __future__ import annotations

from typing import Any

from lagr.wire import messages

TF_MESSAGE = "tf2_msgs/msg/TFMessage"
TRANSFORM = "geometry_msgs/msg/TransformStamped"


def _transform(stamp: Any, parent: str, child: str, pose: Any | None = None) -> Any:
    header = messages.default("std_msgs/msg/Header", stamp=stamp, frame_id=parent)
    out = messages.default(TRANSFORM, header=header, child_frame_id=child)
    if pose is None:
        out.transform.rotation.w = 1.0
        return out
    t, r = out.transform.translation, out.transform.rotation
    t.x, t.y, t.z = pose.position.x, pose.position.y, pose.position.z
    r.x, r.y, r.z, r.w = pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w
    return out


def from_odometry(odom: Any) -> Any:
    """``map → odom`` (identity) and ``odom → base_link`` at the odometry's time."""
    stamp = odom.header.stamp
    return messages.default(TF_MESSAGE, transforms=[
        _transform(stamp, "map", "odom"),
        _transform(stamp, "odom", odom.child_frame_id or "base_link", odom.pose.pose)])


def camera_mount(pair: Any) -> Any:
    """``base_link → <left camera's frame>`` of a ``lagr_msgs/StereoPair``."""
    return messages.default(TF_MESSAGE, transforms=[
        _transform(pair.header.stamp, "base_link", pair.left.header.frame_id, pair.left_in_base)])
