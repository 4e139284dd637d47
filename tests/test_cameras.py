"""Rendered stereo pairs: OpenCV SGBM depth matches the truth depth, and
obstacles and ground differ in colour statistics."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from sim_bridge.cameras import CameraRig, RigParams
from sim_bridge.render import LABELS, Scene
from sim_bridge.world import load_world


@pytest.fixture(scope="module")
def cul_de_sac():
    world = load_world("cul_de_sac")
    return world, Scene(world, seed=3)


def sgbm_depth(left: np.ndarray, right: np.ndarray, fx: float, baseline: float) -> np.ndarray:
    matcher = cv2.StereoSGBM_create(minDisparity=0, numDisparities=64, blockSize=5, P1=8 * 3 * 25, P2=32 * 3 * 25,
                                    uniquenessRatio=5, speckleWindowSize=50, speckleRange=2,
                                    mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY)
    disparity = matcher.compute(cv2.cvtColor(left, cv2.COLOR_RGB2GRAY),
                                cv2.cvtColor(right, cv2.COLOR_RGB2GRAY)).astype(np.float32) / 16.0
    return np.where(disparity > 0.5, fx * baseline / np.maximum(disparity, 1e-3), np.nan)


@pytest.mark.parametrize("pose, pair", [((0.0, 0.0, 0.0), "left"), ((2.0, 0.5, 0.3), "right"),
                                        ((-1.0, -1.0, 2.5), "left")])
def test_sgbm_depth_matches_truth(cul_de_sac, pose, pair):
    world, scene = cul_de_sac
    rig = CameraRig()
    left, right = rig.render_pair(scene, pose, pair, np.random.default_rng(0))
    depth = sgbm_depth(left.rgb, right.rgb, rig.intrinsics.fx, rig.params.baseline_m)
    band = (left.depth > 2.0) & (left.depth < 8.0)
    matched = band & np.isfinite(depth)
    assert matched.sum() > 0.5 * band.sum(), "SGBM should match most of the 2-8 m band"
    relative = np.abs(depth[matched] - left.depth[matched]) / left.depth[matched]
    assert np.median(relative) <= 0.05


def test_pair_is_rectified_and_offset_by_the_baseline(cul_de_sac):
    _, scene = cul_de_sac
    rig = CameraRig()
    left_pos = rig.camera_position("left", "left")
    right_pos = rig.camera_position("left", "right")
    assert np.linalg.norm(left_pos - right_pos) == pytest.approx(rig.params.baseline_m)
    # the right camera sits along the left camera's +x (optical right) axis
    assert (right_pos - left_pos) @ rig.mount_rotation("left")[:, 0] == pytest.approx(rig.params.baseline_m)


def test_obstacles_and_ground_differ_in_colour(cul_de_sac):
    _, scene = cul_de_sac
    left, _ = CameraRig().render_pair(scene, (0.0, 0.0, 0.0), "left", np.random.default_rng(0))
    hsv = cv2.cvtColor(left.rgb, cv2.COLOR_RGB2HSV).astype(float)
    grass = hsv[left.label == LABELS["grass"]]
    for kind in ("tree", "log"):
        obstacle = hsv[left.label == LABELS[kind]]
        assert len(obstacle) > 200, kind
        hue_gap = abs(np.median(obstacle[:, 0]) - np.median(grass[:, 0]))
        assert hue_gap > 15, f"{kind} hue should differ from grass"


def test_pairs_cover_more_than_100_degrees():
    params = RigParams()
    assert params.hfov_deg + 2 * params.pair_yaw_deg >= 100


def test_camera_size_up_to_640x480(cul_de_sac):
    _, scene = cul_de_sac
    rig = CameraRig(RigParams(width=640, height=480))
    left, right = rig.render_pair(scene, (0.0, 0.0, 0.0), "right")
    assert left.rgb.shape == (480, 640, 3) and right.depth.shape == (480, 640)
