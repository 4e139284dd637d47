"""Stereo terrain: points above a fitted ground plane, binned into 0.1 m cells.

The ground plane is fitted by RANSAC to the near-field points in base_link
(the ground is what most of the near field is), so each point gets its
height above the local ground rather than above an assumed flat world.
A cell is an obstacle when enough of its points stand higher than
``obstacle_height``; its confidence grows with the points it holds.

Stereo depth error grows with the square of the range (σ_Z = σ_d Z² / f B):
at 7 m the simulator's 0.12 m baseline and 246 px focal length put a
matched surface ±0.4 m off, enough to fill a 0.85 m corridor with phantom
obstacle. So a cell is an ``OBSTACLE`` only from points within
:func:`obstacle_range` (where σ_Z stays within ``obstacle_depth_sigma``);
farther away it is a ``FAR_OBSTACLE``: the veto controllers keep clear of
it, the optimistic planner may plan past it, and a nearer look settles it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GROUND, OBSTACLE, FAR_OBSTACLE = 0, 1, 2


@dataclass
class TerrainParams:
    resolution: float = 0.1
    min_range: float = 0.5
    max_range: float = 8.0
    obstacle_height: float = 0.15
    max_height: float = 0.9  # eye.rig derives it: above the body, below the cameras (where sky matched on noise lands)
    ground_height: float = 0.08
    min_obstacle_points: int = 3
    near_field: float = 4.0
    ransac_iterations: int = 40
    ransac_tolerance: float = 0.04
    seed: int = 0
    disparity_sigma_px: float = 0.25  # SGBM's sub-pixel error on textured surfaces
    obstacle_depth_sigma: float = 0.12  # m: the depth error an obstacle cell may carry (about a cell)


def obstacle_range(fx: float, baseline: float, params: TerrainParams) -> float:
    """Range (m) within which stereo depth is precise enough to mark obstacles."""
    return min(params.max_range, float(np.sqrt(params.obstacle_depth_sigma * fx * baseline /
                                               params.disparity_sigma_px)))


@dataclass
class Cells:
    x: np.ndarray
    y: np.ndarray
    height: np.ndarray
    confidence: np.ndarray
    kind: np.ndarray


NOMINAL_PLANE = np.array([0.0, 0.0, 1.0, 0.0])  # the ground as the mount says it lies: z = 0 in base_link
MIN_GROUND_POINTS = 50


def fit_ground(points: np.ndarray, params: TerrainParams, rng: np.random.Generator) -> np.ndarray:
    """Plane (a, b, c, d) with a·x + b·y + c·z + d = 0, c > 0, fitted to near ground points."""
    return fit_ground_counted(points, params, rng)[0]


def fit_ground_counted(points: np.ndarray, params: TerrainParams,
                       rng: np.random.Generator) -> tuple[np.ndarray, int]:
    """:func:`fit_ground`, and how many candidate points it had: fewer than ``MIN_GROUND_POINTS`` and the
    plane is the nominal one (the mount's), not a fit."""
    flat = np.hypot(points[:, 0], points[:, 1])
    candidates = points[(flat < params.near_field) & (np.abs(points[:, 2]) < 0.3)]
    if len(candidates) < MIN_GROUND_POINTS:
        return NOMINAL_PLANE.copy(), len(candidates)
    # All hypotheses at once: the same draws, normals and counts as one at a time (the first best
    # wins ties, as before), scored in one matrix product instead of a loop (3.8 -> 1.4 ms a pair).
    picks = np.array([rng.choice(len(candidates), 3, replace=False) for _ in range(params.ransac_iterations)])
    samples = candidates[picks]  # hypothesis x point x xyz
    normals = np.cross(samples[:, 1] - samples[:, 0], samples[:, 2] - samples[:, 0])
    # The norms and offsets one row at a time, as the loop took them: a batched sum may round
    # differently, and a plane off by one bit is another lock-step run.
    norms = np.array([np.linalg.norm(normal) for normal in normals], dtype=normals.dtype)
    usable = norms >= 1e-9
    normals[usable] /= norms[usable, None]
    normals[normals[:, 2] < 0] *= -1
    usable &= normals[:, 2] >= 0.9  # the ground is not a wall
    best = np.array([0.0, 0.0, 1.0, 0.0])
    if usable.any():
        normals, samples = normals[usable], samples[usable]
        offsets = np.array([-normal @ sample[0] for normal, sample in zip(normals, samples, strict=True)])
        counts = np.count_nonzero(np.abs(candidates @ normals.T + offsets) < params.ransac_tolerance, axis=0)
        first_best = int(np.argmax(counts))
        best = np.append(normals[first_best], offsets[first_best])
    return refine_plane(candidates, best, params.ransac_tolerance), len(candidates)


def refine_plane(points: np.ndarray, plane: np.ndarray, tolerance: float) -> np.ndarray:
    """``plane`` refitted by least squares (z = a x + b y + c) to the ``points`` within ``tolerance`` of it."""
    inliers = points[np.abs(points @ plane[:3] + plane[3]) < tolerance]
    if len(inliers) < 3:
        return plane
    a = np.c_[inliers[:, 0], inliers[:, 1], np.ones(len(inliers))]
    coef, *_ = np.linalg.lstsq(a, inliers[:, 2], rcond=None)
    normal = np.array([-coef[0], -coef[1], 1.0])
    scale = np.linalg.norm(normal)
    return np.append(normal / scale, -coef[2] / scale)


def heights(points: np.ndarray, plane: np.ndarray) -> np.ndarray:
    return points @ plane[:3].astype(points.dtype) + np.float32(plane[3])


def group_cells(xy: np.ndarray, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Group points into square cells: (index of each point's cell, cell centre x, cell centre y)."""
    ix = np.floor(xy[:, 0] / resolution).astype(np.int64)
    iy = np.floor(xy[:, 1] / resolution).astype(np.int64)
    unique, inverse = np.unique((ix << 32) + (iy & 0xFFFFFFFF), return_inverse=True)
    cx = ((unique >> 32) + 0.5) * resolution
    cy = (((unique & 0xFFFFFFFF).astype(np.int64) - ((unique & 0x80000000) << 1)) + 0.5) * resolution
    return inverse, cx, cy


def bin_cells(points_map: np.ndarray, h: np.ndarray, params: TerrainParams,
              precise: np.ndarray | None = None) -> Cells:
    """Cells of ``resolution`` from map points and their heights above ground.

    Points not ``precise`` (beyond :func:`obstacle_range`) make a ``FAR_OBSTACLE``
    of a cell with enough tall points, never an ``OBSTACLE``.
    """
    if len(points_map) == 0:
        empty = np.zeros(0, np.float32)
        return Cells(empty, empty, empty, empty, np.zeros(0, np.uint8))
    inverse, cx, cy = group_cells(points_map, params.resolution)
    count = np.bincount(inverse)
    tall = (h > params.obstacle_height) & (h < params.max_height)
    near_tall = tall & precise if precise is not None else tall
    high = np.bincount(inverse, weights=near_tall.astype(np.float64), minlength=len(cx))
    high_any = np.bincount(inverse, weights=tall.astype(np.float64), minlength=len(cx))
    top = np.full(len(cx), -np.inf)
    np.maximum.at(top, inverse, np.minimum(h, params.max_height))
    obstacle = high >= params.min_obstacle_points
    far = ~obstacle & (high_any >= params.min_obstacle_points)
    ground = ~obstacle & ~far & (top < params.obstacle_height)  # cells seen only high up are neither
    keep = obstacle | far | ground
    kind = np.where(obstacle, OBSTACLE, np.where(far, FAR_OBSTACLE, GROUND))
    return Cells(
        cx[keep].astype(np.float32), cy[keep].astype(np.float32),
        np.where(obstacle | far, top, np.maximum(top, 0.0))[keep].astype(np.float32),
        np.minimum(1.0, count / 10.0)[keep].astype(np.float32),
        kind[keep].astype(np.uint8),
    )
