"""One eye cycle: a stereo pair and the robot pose in, terrain and
traversability cells in the ``map`` frame out. No I/O, so it is tested on
rendered pairs and benchmarked on its own.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from eye.geometry import planar_transform, transform_points
from eye.rig import RigOverrides, RigSettings, derive
from eye.stereo import Matcher, MatcherParams, points_camera
from eye.terrain import Cells, TerrainParams, bin_cells, fit_ground_counted, group_cells, heights, obstacle_range
from eye.traversability import ColourModel, ColourParams, colour_bins
from lagr.vehicle.vehicle_profile import VehicleProfile, load_vehicle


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

    def key(self) -> tuple:
        return (self.width, self.height, self.fx, self.cx, self.cy, self.baseline, self.left_in_base.tobytes())

    def scaled(self, scale: float, size: tuple[int, int]) -> Calibration:
        """The same rig at a working resolution (pixel centres kept where they are)."""
        if scale == 1.0:
            return self
        sx, sy = size[0] / self.width, size[1] / self.height
        return Calibration(size[0], size[1], self.fx * sx, (self.cx + 0.5) * sx - 0.5, (self.cy + 0.5) * sy - 0.5,
                           self.baseline, self.left_in_base)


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
    memory_frames: int = 48  # about 6 s of both pairs at 4 Hz
    memory_pixels: int = 4000  # ground pixels remembered per frame


@dataclass
class EyeResult:
    terrain: Cells
    traversability: TraversabilityCells
    disparity: np.ndarray  # at the working resolution
    cost_image: np.ndarray  # per processed pixel (step grid), NaN above the horizon
    ground_points: int = 0  # the ground fit's candidates; fewer than MIN_GROUND_POINTS: the nominal plane
    labelled: int = 0  # pixels the colour model learnt from


@dataclass(frozen=True)
class Tuned:
    """The processing of one rig: its settings, and the matcher and parameters they make."""

    rig: RigSettings
    matcher: Matcher
    params: EyeParams


class EyeProcessor:
    """One eye's processing; every stereo and terrain setting follows from each calibration it is given
    (:mod:`eye.rig`), for ``vehicle``'s body, with ``overrides`` set by hand."""

    def __init__(self, params: EyeParams | None = None, vehicle: VehicleProfile | None = None,
                 overrides: RigOverrides | None = None,
                 on_new_rig: Callable[[Calibration, RigSettings], None] | None = None) -> None:
        self.params = params or EyeParams()
        self.vehicle = vehicle or load_vehicle()
        self.overrides = overrides or RigOverrides()
        self.on_new_rig = on_new_rig  # told once per rig, when its settings are derived
        self._tuned: dict[tuple, Tuned] = {}
        self.tuned: Tuned | None = None  # the last rig's
        self.model = ColourModel(self.params.colour)
        self.rng = np.random.default_rng(self.params.terrain.seed)
        self._rays: dict = {}
        # What the ground looked like lately (colour bins and map positions of ground pixels):
        # a hazard is reported after the robot has driven over the place, when the cameras
        # no longer see it, so the place is looked up in memory.
        self._memory: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=self.params.memory_frames)
        self._hazards_seen: set[tuple[float, float]] = set()

    def _grid_rays(self, cal: Calibration) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        key = (cal.width, cal.height, cal.fx, cal.cx, cal.cy, self.params.step)
        if key not in self._rays:
            step = self.params.step
            rows, cols = np.mgrid[0:cal.height:step, 0:cal.width:step]
            rays = np.stack([(cols - cal.cx) / cal.fx, (rows - cal.cy) / cal.fx, np.ones_like(cols, float)], -1)
            self._rays[key] = (rays.reshape(-1, 3).astype(np.float32), rows.reshape(-1), cols.reshape(-1))
        return self._rays[key]

    def tune(self, cal: Calibration) -> Tuned:
        """The settings for ``cal``'s rig (derived once per rig; :class:`eye.rig.RigError` if it is unusable)."""
        key = cal.key()
        tuned = self._tuned.get(key)
        if tuned is None:
            rig = derive(cal, self.vehicle, self.overrides)
            p = self.params
            terrain = replace(p.terrain, max_range=rig.max_range_m, near_field=rig.ground_band_m,
                              max_height=rig.max_height_m)
            tuned = self._tuned[key] = Tuned(rig, Matcher(replace(p.matcher, num_disparities=rig.num_disparities)),
                                             replace(p, terrain=terrain, label_range=rig.label_range_m))
            if self.on_new_rig is not None:
                self.on_new_rig(cal, rig)
        return tuned

    @property
    def rig(self) -> RigSettings | None:
        """The settings of the last rig processed."""
        return self.tuned.rig if self.tuned is not None else None

    def process(self, left: np.ndarray, right: np.ndarray, cal: Calibration, pose: tuple[float, float, float],
                hazards: np.ndarray | None = None) -> EyeResult:
        """One pair (RigError, before any work, for a calibration no eye can use)."""
        tuned = self.tuned = self.tune(cal)
        if tuned.rig.scale != 1.0:  # the working resolution: what the 4 Hz budget allows at this rig
            left = cv2.resize(left, tuned.rig.work_size, interpolation=cv2.INTER_AREA)
            right = cv2.resize(right, tuned.rig.work_size, interpolation=cv2.INTER_AREA)
            cal = cal.scaled(tuned.rig.scale, tuned.rig.work_size)
        p = tuned.params
        base_to_map = planar_transform(*pose)
        disparity = tuned.matcher.disparity(left, right)

        # --- stereo terrain ---
        pts_cam, pix = points_camera(disparity, cal.fx, cal.cx, cal.cy, cal.baseline, p.step)
        pts_base = transform_points(cal.left_in_base, pts_cam)
        plane, ground_points = fit_ground_counted(pts_base, p.terrain, self.rng)
        h = heights(pts_base, plane)
        flat = np.hypot(pts_base[:, 0], pts_base[:, 1])
        in_range = (flat >= p.terrain.min_range) & (flat <= p.terrain.max_range)
        pts_map = transform_points(base_to_map, pts_base)
        reach = obstacle_range(cal.fx, cal.baseline, p.terrain)
        precise = flat <= reach
        terrain = bin_cells(pts_map[in_range], h[in_range], p.terrain, precise[in_range])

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
        # Pixels with precise stereo sit at their measured point; the ground plane places those
        # beyond stereo's range (nearer ones without stereo are usually the parts of obstacles it
        # could not match, and the plane would throw them far behind the obstacle). Between the
        # precise reach and the range, stereo's depth is too loose to place a pixel: one it finds
        # on the ground goes where its ray meets the ground plane, one standing up goes nowhere
        # (its far-obstacle cell says enough) — placed at its loose depth, a log's pixels smeared
        # half a metre behind the log and closed the passage there with "obstacle colour".
        ground_dist = np.hypot(ground_xy[:, 0], ground_xy[:, 1])
        beyond = on_ground & (ground_dist > p.terrain.max_range)
        where_base = np.where(beyond[:, None], ground_xy, np.nan).astype(np.float32)
        solid = h < p.terrain.max_height  # sky pixels matched on noise land above the cameras: no place
        exact = solid & precise
        where_base[index[exact]] = pts_base[exact, :2]
        loose = solid & ~precise
        loose_ground = loose & (h < p.terrain.ground_height) & on_ground[index]
        where_base[index[loose & ~loose_ground]] = np.nan
        where_base[index[loose_ground]] = ground_xy[index[loose_ground]]
        seen = np.isfinite(where_base[:, 0])
        where_map = where_base @ base_to_map[:2, :2].T.astype(np.float32) + base_to_map[:2, 3].astype(np.float32)

        # --- self-supervised labels and the colour model ---
        bins = colour_bins(left)[rows, cols]
        near = in_range & (flat <= min(p.label_range, reach))  # only precise stereo teaches the colour model
        ground_label = np.zeros(len(bins), bool)
        obstacle_label = np.zeros(len(bins), bool)
        ground_label[index[near & (h < p.terrain.ground_height)]] = True
        obstacle_label[index[near & (h > p.terrain.obstacle_height) & solid]] = True
        hazard_label = np.zeros(len(bins), bool)
        remembered = np.zeros(0, np.int64)
        ground_now = np.nonzero(seen & on_ground)[0]
        if hazards is not None and len(hazards):
            hazard_label[ground_now[_near_any(where_map[ground_now], hazards, p.hazard_radius)]] = True
            ground_label &= ~hazard_label
            remembered = self._recall(hazards)
        self.model.update(bins[ground_label], bins[obstacle_label], np.concatenate([bins[hazard_label], remembered]))
        if len(ground_now):
            keep = ground_now if len(ground_now) <= p.memory_pixels else self.rng.choice(
                ground_now, p.memory_pixels, replace=False)
            self._memory.append((bins[keep], where_map[keep]))
        cost = self.model.classify(bins)
        cost_image = np.where(seen, cost, np.nan).astype(np.float32)

        # --- cells ---
        traversability = self._cells(where_map[seen], cost[seen], np.hypot(*where_base[seen].T))
        return EyeResult(terrain, traversability, disparity, cost_image, ground_points,
                         int(ground_label.sum() + obstacle_label.sum()))

    def _recall(self, hazards: np.ndarray) -> np.ndarray:
        """Colour bins of remembered ground pixels near hazards not seen before."""
        fresh = [tuple(h) for h in np.asarray(hazards)[:, :2] if tuple(h) not in self._hazards_seen]
        if not fresh:
            return np.zeros(0, np.int64)
        self._hazards_seen.update(fresh)
        points = np.array(fresh)
        found = [b[_near_any(xy, points, self.params.hazard_radius)] for b, xy in self._memory]
        return np.concatenate(found) if found else np.zeros(0, np.int64)

    def _cells(self, xy: np.ndarray, cost: np.ndarray, distance: np.ndarray) -> TraversabilityCells:
        if len(xy) == 0:
            empty = np.zeros(0, np.float32)
            return TraversabilityCells(empty, empty, empty, empty)
        inverse, cx, cy = group_cells(xy, self.params.colour_resolution)
        count = np.bincount(inverse)
        mean = np.bincount(inverse, weights=cost) / count
        near = np.bincount(inverse, weights=distance) / count
        # more pixels and a nearer view make a cell surer; far cells are seen by few, grazing pixels
        confidence = np.minimum(1.0, count / 4.0) * np.clip(1.0 - near / (1.2 * self.params.colour_range), 0.1, 1)
        return TraversabilityCells(cx.astype(np.float32), cy.astype(np.float32), mean.astype(np.float32),
                                   confidence.astype(np.float32))



def _near_any(xy: np.ndarray, points: np.ndarray, radius: float) -> np.ndarray:
    """Mask of the rows of ``xy`` within ``radius`` of any of ``points``."""
    close = np.zeros(len(xy), bool)
    for x0, y0 in np.asarray(points)[:, :2]:
        close |= (xy[:, 0] - x0) ** 2 + (xy[:, 1] - y0) ** 2 < radius * radius
    return close
