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

from lagr.vehicle.vehicle_profile import CameraMount
from lagr.wire import messages
from sim_bridge.render import OPTICAL_IN_BODY, Camera, Frame, Intrinsics, Scene, render, rot_y, rot_z

PAIR_YAW_SIGN = {"left": 1.0, "right": -1.0}


_MOUNT = CameraMount()  # the simulator's own rig, declared with the vehicle profiles' cameras


@dataclass
class RigParams:
    width: int = _MOUNT.width
    height: int = _MOUNT.height
    hfov_deg: float = _MOUNT.hfov_deg
    mount_x: float = _MOUNT.mount_x_m  # ahead of base_link
    mount_z: float = _MOUNT.mount_z_m  # above the ground
    pitch_deg: float = _MOUNT.pitch_deg
    pair_yaw_deg: float = _MOUNT.pair_yaw_deg
    baseline_m: float = _MOUNT.baseline_m
    noise_sigma: float = 1.5

    @classmethod
    def from_mount(cls, mount: CameraMount, size: tuple[int, int] | None = None) -> RigParams:
        """A vehicle profile's cameras (``size``: another image size)."""
        width, height = size or (mount.width, mount.height)
        return cls(width, height, mount.hfov_deg, mount.mount_x_m, mount.mount_z_m, mount.pitch_deg,
                   mount.pair_yaw_deg, mount.baseline_m)


# A car rig: a public driving dataset's geometry (1242x375, 81.5° wide, 0.54 m apart, 1.65 m up, level,
# looking ahead), for the eye's benchmarks and tests on a rig far from the simulator's.
CAR_RIG = RigParams(width=1242, height=375, hfov_deg=81.5, mount_z=1.65, pitch_deg=0.0, pair_yaw_deg=0.0,
                    baseline_m=0.54)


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
