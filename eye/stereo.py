"""Stereo depth: OpenCV semi-global matching on a rectified pair, tuned once
for both the simulator's cameras and real images (see the Middlebury test).

``Matcher.disparity`` returns float disparities in pixels (NaN where the
matcher gives none); ``points_camera`` turns them into 3-D points in the
left camera's optical frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass
class MatcherParams:
    num_disparities: int = 64  # multiple of 16; 64 px is 0.46 m at the simulator's 246 px × 0.12 m
    block_size: int = 5
    uniqueness: int = 5
    speckle_window: int = 100
    speckle_range: int = 2
    disp12_max_diff: int = 1
    edge_jump: float = 2.0  # px; 0 keeps depth-edge pixels
    edge_window_h: int = 7  # px: also drop pixels whose row neighbourhood this wide spans > edge_jump_h
    edge_jump_h: float = 1.0  # px


class Matcher:
    def __init__(self, params: MatcherParams | None = None) -> None:
        self.params = p = params or MatcherParams()
        self._sgbm = cv2.StereoSGBM_create(
            minDisparity=0, numDisparities=p.num_disparities, blockSize=p.block_size,
            P1=8 * p.block_size ** 2, P2=32 * p.block_size ** 2, uniquenessRatio=p.uniqueness,
            speckleWindowSize=p.speckle_window, speckleRange=p.speckle_range, disp12MaxDiff=p.disp12_max_diff,
            mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY,
        )

    def disparity(self, left_rgb: np.ndarray, right_rgb: np.ndarray) -> np.ndarray:
        gl = cv2.cvtColor(left_rgb, cv2.COLOR_RGB2GRAY) if left_rgb.ndim == 3 else left_rgb
        gr = cv2.cvtColor(right_rgb, cv2.COLOR_RGB2GRAY) if right_rgb.ndim == 3 else right_rgb
        # SGBM leaves the leftmost num_disparities columns empty (20 % of a 320 px image);
        # padding both images on the left lets those pixels match at the disparities they can have.
        pad = self.params.num_disparities
        gl = cv2.copyMakeBorder(gl, 0, 0, pad, 0, cv2.BORDER_REPLICATE)
        gr = cv2.copyMakeBorder(gr, 0, 0, pad, 0, cv2.BORDER_REPLICATE)
        raw = self._sgbm.compute(gl, gr)[:, pad:].astype(np.float32) / 16.0
        raw[raw <= 0.0] = np.nan
        # a pixel in column u can only match within the right image: disparity <= u
        # (larger ones matched the padding)
        raw[raw > np.arange(raw.shape[1], dtype=np.float32)[None, :]] = np.nan
        if self.params.edge_jump > 0:
            # At a depth edge the block matcher blends the two surfaces and places points in
            # the gap between them (behind a trunk, in open ground): drop pixels whose 3x3
            # neighbourhood spans more than ``edge_jump`` px of disparity.
            filled = np.nan_to_num(raw, nan=0.0)
            kernel = np.ones((3, 3), np.uint8)
            spread = cv2.dilate(filled, kernel) - cv2.erode(np.where(np.isnan(raw), 1e6, raw).astype(np.float32),
                                                             kernel)
            raw[spread > self.params.edge_jump] = np.nan
        if self.params.edge_window_h > 1:
            # The blend across a vertical depth edge (a log end, a trunk) spreads over a few
            # columns in small steps the 3x3 test misses. Along a row the ground's disparity
            # is constant, so a wide row window can look for smaller jumps without eating ground.
            kernel = np.ones((1, self.params.edge_window_h), np.uint8)
            filled = np.nan_to_num(raw, nan=0.0)
            low = cv2.erode(np.where(np.isnan(raw), 1e6, raw).astype(np.float32), kernel)
            spread = cv2.dilate(filled, kernel) - low
            raw[spread > self.params.edge_jump_h] = np.nan
        return raw


def points_camera(disparity: np.ndarray, fx: float, cx: float, cy: float, baseline: float,
                  step: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """3-D points (N×3, optical frame) of every ``step``-th valid pixel, and their (row, col)."""
    d = disparity[::step, ::step]
    rows, cols = np.nonzero(np.isfinite(d))
    disp = d[rows, cols]
    rows, cols = rows * step, cols * step
    z = fx * baseline / disp
    x = (cols - cx) * z / fx
    y = (rows - cy) * z / fx
    return np.stack([x, y, z], -1).astype(np.float32), np.stack([rows, cols], -1)
