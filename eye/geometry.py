"""Frames for the eyes: camera optical frame → base_link → map, and the
robot pose at an image's time stamp, interpolated from the pose history."""

from __future__ import annotations

import bisect
import math
from collections import deque

import numpy as np


def quaternion_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    n = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def yaw_of(q) -> float:
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def planar_transform(x: float, y: float, yaw: float) -> np.ndarray:
    """base_link → map as a 4×4 matrix (flat ground: no roll or pitch)."""
    c, s = math.cos(yaw), math.sin(yaw)
    t = np.eye(4)
    t[:2, :2] = [[c, -s], [s, c]]
    t[:2, 3] = (x, y)
    return t


def pose_transform(pose) -> np.ndarray:
    """geometry_msgs/Pose → 4×4 matrix."""
    t = np.eye(4)
    t[:3, :3] = quaternion_matrix(pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w)
    t[:3, 3] = (pose.position.x, pose.position.y, pose.position.z)
    return t


def transform_points(t: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ t[:3, :3].T.astype(points.dtype) + t[:3, 3].astype(points.dtype)


class PoseHistory:
    """A short history of (t, x, y, yaw); ``at(t)`` interpolates or says None."""

    def __init__(self, horizon_s: float = 5.0, max_gap_s: float = 0.2) -> None:
        self.horizon_s = horizon_s
        self.max_gap_s = max_gap_s
        self._times: deque[float] = deque()
        self._poses: deque[tuple[float, float, float]] = deque()

    def add(self, t: float, x: float, y: float, yaw: float) -> None:
        if self._times and t <= self._times[-1]:
            if t < self._times[-1] - 1.0:  # the clock went back: a new history
                self.clear()
            else:
                return
        self._times.append(t)
        self._poses.append((x, y, yaw))
        while self._times and self._times[0] < t - self.horizon_s:
            self._times.popleft()
            self._poses.popleft()

    def clear(self) -> None:
        self._times.clear()
        self._poses.clear()

    def at(self, t: float) -> tuple[float, float, float] | None:
        times = self._times
        if not times or t < times[0] - self.max_gap_s or t > times[-1] + self.max_gap_s:
            return None
        i = bisect.bisect_left(times, t)
        if i == 0:
            return self._poses[0] if times[0] - t <= self.max_gap_s else None
        if i == len(times):
            return self._poses[-1] if t - times[-1] <= self.max_gap_s else None
        t0, t1 = times[i - 1], times[i]
        if t1 - t0 > self.max_gap_s:
            return None
        f = (t - t0) / (t1 - t0) if t1 > t0 else 0.0
        (x0, y0, a0), (x1, y1, a1) = self._poses[i - 1], self._poses[i]
        da = math.remainder(a1 - a0, 2 * math.pi)
        return x0 + f * (x1 - x0), y0 + f * (y1 - y0), a0 + f * da
