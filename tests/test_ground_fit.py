"""The ground plane's RANSAC scores all hypotheses in one matrix product; this
holds it to the one-hypothesis-at-a-time loop, on the stereo points of rendered
pairs and on point sets that leave few or no hypotheses usable: the same draws,
the same winning hypothesis, the same plane.

The plane is compared to within 1e-9, not bit for bit: a matrix product and a
matrix-vector product are different BLAS kernels, which on another processor
may round a point's residual differently in the last place, and only a point
lying on the tolerance's edge to the last bit could then change a count. On one
machine each formulation repeats exactly, which is what lock-step needs."""

from __future__ import annotations

import numpy as np
import pytest

from eye.geometry import transform_points
from eye.stereo import Matcher, points_camera
from eye.terrain import TerrainParams, fit_ground, refine_plane
from sim_bridge.render import Scene
from sim_bridge.world import load_world
from tests.test_eye_processing import RIG, calibration


def fit_ground_one_at_a_time(points: np.ndarray, params: TerrainParams, rng: np.random.Generator) -> np.ndarray:
    """``fit_ground`` as a plain loop over its candidate planes, kept as the reference (the refinement is the same)."""
    flat = np.hypot(points[:, 0], points[:, 1])
    candidates = points[(flat < params.near_field) & (np.abs(points[:, 2]) < 0.3)]
    if len(candidates) < 50:
        return np.array([0.0, 0.0, 1.0, 0.0])
    best, best_count = np.array([0.0, 0.0, 1.0, 0.0]), -1
    for _ in range(params.ransac_iterations):
        sample = candidates[rng.choice(len(candidates), 3, replace=False)]
        normal = np.cross(sample[1] - sample[0], sample[2] - sample[0])
        norm = np.linalg.norm(normal)
        if norm < 1e-9:
            continue
        normal /= norm
        if normal[2] < 0:
            normal = -normal
        if normal[2] < 0.9:
            continue
        d = -normal @ sample[0]
        count = int(np.count_nonzero(np.abs(candidates @ normal + d) < params.ransac_tolerance))
        if count > best_count:
            best, best_count = np.append(normal, d), count
    return refine_plane(candidates, best, params.ransac_tolerance)


def _stereo_points(seed: int) -> list[np.ndarray]:
    scene, matcher = Scene(load_world("cul_de_sac"), seed=seed), Matcher()
    views = []
    for i, pair in enumerate(("left", "right", "left", "right")):
        left, right = RIG.render_pair(scene, (0.8 * i, 0.3 * i, 0.5 * i), pair, np.random.default_rng(seed))
        cal = calibration(pair)
        pts, _ = points_camera(matcher.disparity(left.rgb, right.rgb), cal.fx, cal.cx, cal.cy, cal.baseline, 2)
        views.append(transform_points(cal.left_in_base, pts))
    return views


@pytest.mark.parametrize("seed", [0, 3])
def test_batched_ransac_is_the_loop_bit_for_bit_on_stereo_points(seed):
    params = TerrainParams()
    new_rng, old_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    for points in _stereo_points(seed) * 5:  # later rounds draw other hypotheses from the same points
        assert points.dtype == np.float32 and len(points) > 1000
        new, old = fit_ground(points, params, new_rng), fit_ground_one_at_a_time(points, params, old_rng)
        assert new.dtype == old.dtype and np.allclose(new, old, rtol=0, atol=1e-9)
    assert np.array_equal(new_rng.random(4), old_rng.random(4))  # and they drew the same random numbers


def test_batched_ransac_is_the_loop_where_few_or_no_hypotheses_are_usable():
    params = TerrainParams()
    rng = np.random.default_rng(1)
    ground = np.c_[rng.uniform(-3, 3, (400, 2)), rng.normal(0, 0.01, 400)].astype(np.float32)
    wall = np.c_[rng.uniform(0.5, 3, 400), np.full(400, 1.0), rng.uniform(-0.29, 0.29, 400)].astype(np.float32)
    repeated = np.repeat(ground[:2], 200, axis=0)  # every sample degenerate: no plane through it
    for points in (ground, wall, np.vstack([wall, ground[:30]]), repeated, ground[:40]):
        a, b = np.random.default_rng(7), np.random.default_rng(7)
        new, old = fit_ground(points, params, a), fit_ground_one_at_a_time(points, params, b)
        assert new.dtype == old.dtype and np.allclose(new, old, rtol=0, atol=1e-9)
    assert abs(fit_ground(ground, params, np.random.default_rng(0))[2] - 1.0) < 1e-3  # and it finds the ground
