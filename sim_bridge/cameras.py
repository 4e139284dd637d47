"""The LAGR camera mast: two rectified stereo pairs, yawed ±20° about the mast.

Each pair's cameras sit ``baseline/2`` either side of the pair's centre along
its optical x axis, share one orientation (rectified by construction) and
look ``pitch_deg`` below the horizon. The pairs together see
``hfov + 2·pair_yaw`` ≥ 100° ahead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lagr.wire import messages
from sim_bridge.render import OPTICAL_IN_BODY, Camera, Frame, Intrinsics, Scene, render, rot_y, rot_z

PAIR_YAW_SIGN = {"left": 1.0, "right": -1.0}


@dataclass
class RigParams:
    width: int = 320
    height: int = 240
    hfov_deg: float = 66.0
    mount_x: float = 0.05  # ahead of base_link
    mount_z: float = 1.0  # above the ground
    pitch_deg: float = 12.0
    pair_yaw_deg: float = 20.0
    baseline_m: float = 0.12
    noise_sigma: float = 1.5


def quaternion_from_matrix(r: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix."""
    w = math.sqrt(max(0.0, 1 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + r[0, 0] - r[1, 1] - r[2, 2])) / 2, r[2, 1] - r[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - r[0, 0] + r[1, 1] - r[2, 2])) / 2, r[0, 2] - r[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - r[0, 0] - r[1, 1] + r[2, 2])) / 2, r[1, 0] - r[0, 1])
    return x, y, z, w


class CameraRig:
    def __init__(self, params: RigParams | None = None) -> None:
        self.params = params or RigParams()
        p = self.params
        self.intrinsics = Intrinsics.from_hfov(p.width, p.height, p.hfov_deg)
        self.camera = Camera(self.intrinsics)

    def mount_rotation(self, pair: str) -> np.ndarray:
        """Optical frame → base_link for both cameras of ``pair``."""
        p = self.params
        return rot_z(math.radians(p.pair_yaw_deg) * PAIR_YAW_SIGN[pair]) @ rot_y(math.radians(p.pitch_deg)) \
            @ OPTICAL_IN_BODY

    def camera_position(self, pair: str, side: str) -> np.ndarray:
        """Optical centre of one camera in base_link."""
        p = self.params
        rotation = self.mount_rotation(pair)
        offset = (-0.5 if side == "left" else 0.5) * p.baseline_m
        return np.array([p.mount_x, 0.0, p.mount_z]) + rotation[:, 0] * offset

    def left_in_base(self, pair: str):
        x, y, z = self.camera_position(pair, "left")
        qx, qy, qz, qw = quaternion_from_matrix(self.mount_rotation(pair))
        pose = messages.default("geometry_msgs/msg/Pose")
        pose.position.x, pose.position.y, pose.position.z = float(x), float(y), float(z)
        pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = qx, qy, qz, qw
        return pose

    def render_pair(self, scene: Scene, pose: tuple[float, float, float], pair: str,
                    rng: np.random.Generator | None = None) -> tuple[Frame, Frame]:
        x, y, yaw = pose
        to_map = rot_z(yaw)
        rotation = to_map @ self.mount_rotation(pair)
        frames = []
        for side in ("left", "right"):
            position = np.array([x, y, 0.0]) + to_map @ self.camera_position(pair, side)
            frames.append(render(scene, self.camera, position, rotation, rng, self.params.noise_sigma))
        return frames[0], frames[1]
