"""One eye cycle: a stereo pair and the robot pose in, terrain and
traversability cells in the ``map`` frame out. No I/O, so it is tested on
rendered pairs and benchmarked on its own.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from eye.geometry import planar_transform, transform_points
from eye.stereo import Matcher, MatcherParams, points_camera
from eye.terrain import Cells, TerrainParams, bin_cells, fit_ground, heights
from eye.traversability import ColourModel, ColourParams, colour_bins


@dataclass
class Calibration:
    """A rectified pair: intrinsics of the left camera, baseline, left camera pose in base_link."""

    width: int
    height: int
    fx: float
    cx: float
    cy: float
    baseline: float
    left_in_base: np.ndarray  # 4×4


@dataclass
class TraversabilityCells:
    x: np.ndarray
    y: np.ndarray
    cost: np.ndarray
    confidence: np.ndarray


@dataclass
class EyeParams:
    matcher: MatcherParams = field(default_factory=MatcherParams)
    terrain: TerrainParams = field(default_factory=TerrainParams)
    colour: ColourParams = field(default_factory=ColourParams)
    step: int = 2  # work on every 2nd pixel in both directions
    label_range: float = 6.0  # stereo labels the colour model within this range
    hazard_radius: float = 1.0  # pixels on the ground this close to a hazard are "not traversable"
    colour_range: float = 25.0
    colour_resolution: float = 0.1


@dataclass
class EyeResult:
    terrain: Cells
    traversability: TraversabilityCells
    disparity: np.ndarray
    cost_image: np.ndarray  # per processed pixel (step grid), NaN above the horizon


class EyeProcessor:
    def __init__(self, params: EyeParams | None = None) -> None:
        self.params = params or EyeParams()
        self.matcher = Matcher(self.params.matcher)
        self.model = ColourModel(self.params.colour)
        self.rng = np.random.default_rng(self.params.terrain.seed)
        self._rays: dict = {}

    def _grid_rays(self, cal: Calibration) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        key = (cal.width, cal.height, cal.fx, cal.cx, cal.cy, self.params.step)
        if key not in self._rays:
            step = self.params.step
            rows, cols = np.mgrid[0:cal.height:step, 0:cal.width:step]
            rays = np.stack([(cols - cal.cx) / cal.fx, (rows - cal.cy) / cal.fx, np.ones_like(cols, float)], -1)
            self._rays[key] = (rays.reshape(-1, 3).astype(np.float32), rows.reshape(-1), cols.reshape(-1))
        return self._rays[key]

    def process(self, left: np.ndarray, right: np.ndarray, cal: Calibration, pose: tuple[float, float, float],
                hazards: np.ndarray | None = None) -> EyeResult:
        p = self.params
        base_to_map = planar_transform(*pose)
        disparity = self.matcher.disparity(left, right)

        # --- stereo terrain ---
        pts_cam, pix = points_camera(disparity, cal.fx, cal.cx, cal.cy, cal.baseline, p.step)
        pts_base = transform_points(cal.left_in_base, pts_cam)
        plane = fit_ground(pts_base, p.terrain, self.rng)
        h = heights(pts_base, plane)
        flat = np.hypot(pts_base[:, 0], pts_base[:, 1])
        in_range = (flat >= p.terrain.min_range) & (flat <= p.terrain.max_range)
        pts_map = transform_points(base_to_map, pts_base)
        terrain = bin_cells(pts_map[in_range], h[in_range], p.terrain)

        # --- where every processed pixel lies on the ground (or at its stereo point) ---
        rays, rows, cols = self._grid_rays(cal)
        rot, origin = cal.left_in_base[:3, :3].astype(np.float32), cal.left_in_base[:3, 3].astype(np.float32)
        rays_base = rays @ rot.T
        normal, offset = plane[:3].astype(np.float32), np.float32(plane[3])
        denom = rays_base @ normal
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -(origin @ normal + offset) / denom
        ground_xy = origin[:2] + t[:, None] * rays_base[:, :2]
        on_ground = (denom < -1e-6) & (t > 0) & (np.hypot(ground_xy[:, 0], ground_xy[:, 1]) < p.colour_range)
        grid_w = len(range(0, cal.width, p.step))
        index = (pix[:, 0] // p.step) * grid_w + pix[:, 1] // p.step
        where_base = np.where(on_ground[:, None], ground_xy, np.nan).astype(np.float32)
        where_base[index] = pts_base[:, :2]  # pixels with stereo sit at their measured point
        seen = np.isfinite(where_base[:, 0])
        where_map = where_base @ base_to_map[:2, :2].T.astype(np.float32) + base_to_map[:2, 3].astype(np.float32)

        # --- self-supervised labels and the colour model ---
        bins = colour_bins(left)[rows, cols]
        near = in_range & (flat <= p.label_range)
        ground_label = np.zeros(len(bins), bool)
        obstacle_label = np.zeros(len(bins), bool)
        ground_label[index[near & (h < p.terrain.ground_height)]] = True
        obstacle_label[index[near & (h > p.terrain.obstacle_height)]] = True
        hazard_label = np.zeros(len(bins), bool)
        if hazards is not None and len(hazards):
            hx, hy = hazards[:, 0], hazards[:, 1]
            candidates = np.nonzero(seen & on_ground)[0]
            px, py = where_map[candidates, 0], where_map[candidates, 1]
            close = np.zeros(len(candidates), bool)
            for x0, y0 in zip(hx, hy, strict=True):
                close |= (px - x0) ** 2 + (py - y0) ** 2 < p.hazard_radius ** 2
            hazard_label[candidates[close]] = True
            ground_label &= ~hazard_label
        self.model.update(bins[ground_label], bins[obstacle_label], bins[hazard_label])
        cost = self.model.classify(bins)
        cost_image = np.where(seen, cost, np.nan).astype(np.float32)

        # --- cells ---
        traversability = self._cells(where_map[seen], cost[seen], np.hypot(*where_base[seen].T))
        return EyeResult(terrain, traversability, disparity, cost_image)

    def _cells(self, xy: np.ndarray, cost: np.ndarray, distance: np.ndarray) -> TraversabilityCells:
        if len(xy) == 0:
            empty = np.zeros(0, np.float32)
            return TraversabilityCells(empty, empty, empty, empty)
        res = self.params.colour_resolution
        ix = np.floor(xy[:, 0] / res).astype(np.int64)
        iy = np.floor(xy[:, 1] / res).astype(np.int64)
        keys = (ix << 32) + (iy & 0xFFFFFFFF)
        unique, inverse = np.unique(keys, return_inverse=True)
        count = np.bincount(inverse)
        mean = np.bincount(inverse, weights=cost) / count
        near = np.bincount(inverse, weights=distance) / count
        cx = ((unique >> 32) + 0.5) * res
        cy = (((unique & 0xFFFFFFFF).astype(np.int64) - ((unique & 0x80000000) << 1)) + 0.5) * res
        # more pixels and a nearer view make a cell surer; far cells are seen by few, grazing pixels
        confidence = np.minimum(1.0, count / 4.0) * np.clip(1.0 - near / (1.2 * self.params.colour_range), 0.1, 1)
        return TraversabilityCells(cx.astype(np.float32), cy.astype(np.float32), mean.astype(np.float32),
                                   confidence.astype(np.float32))

