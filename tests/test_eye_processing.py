"""The eye's processing on rendered pairs and on real images: stereo depth
and terrain against the simulator's truth, SGBM-level accuracy on the
Middlebury motorcycle pair, and self-supervised colour learning of mud."""

from __future__ import annotations

import math

import numpy as np
import pytest
from skimage import data

from eye.geometry import planar_transform, pose_transform, transform_points
from eye.processor import Calibration, EyeProcessor
from eye.stereo import Matcher
from eye.terrain import TerrainParams, obstacle_range
from lagr.vehicle import geo
from lowlevel.hazards import WHEEL_SLIP, HazardDetector
from sim_bridge.cameras import CameraRig
from sim_bridge.render import LABELS, Scene
from sim_bridge.sensors import Sensors
from sim_bridge.vehicle import Vehicle
from sim_bridge.world import load_world

RIG = CameraRig()


def calibration(pair: str) -> Calibration:
    k = RIG.intrinsics
    return Calibration(k.width, k.height, k.fx, k.cx, k.cy, RIG.params.baseline_m,
                       pose_transform(RIG.left_in_base(pair)))


def truth_points(frame, cal: Calibration, pose):
    """Map points, base points and labels of every pixel with true depth."""
    k = RIG.intrinsics
    rows, cols = np.mgrid[0:k.height, 0:k.width]
    ok = np.isfinite(frame.depth)
    z = frame.depth[ok]
    cam = np.stack([(cols[ok] - k.cx) * z / k.fx, (rows[ok] - k.cy) * z / k.fx, z], -1)
    base = transform_points(cal.left_in_base, cam)
    return transform_points(planar_transform(*pose), base), base, frame.label[ok], ok


def cells(xy: np.ndarray) -> set:
    return set(map(tuple, np.floor(xy / 0.1).astype(int)))


POSES = [((0.0, 0.0, 0.0), "left"), ((1.5, 0.5, 0.4), "right"), ((3.0, -1.0, -0.3), "left"), ((2.0, 1.0, 2.0), "right")]


@pytest.mark.parametrize("seed", [0, 1])
def test_stereo_depth_and_terrain_cells_match_truth(seed):
    """Pooled over four views: depth error, obstacle cells found, open ground not called obstacle."""
    world = load_world("cul_de_sac")
    scene = Scene(world, seed=seed)
    found_total = truth_total = false_total = open_total = 0
    for pose, pair in POSES:
        left, right = RIG.render_pair(scene, pose, pair, np.random.default_rng(seed + 1))
        cal = calibration(pair)
        result = EyeProcessor().process(left.rgb, right.rgb, cal, pose)
        depth = cal.fx * cal.baseline / result.disparity
        band = np.isfinite(depth) & (left.depth > 2) & (left.depth < 8)
        assert np.median(np.abs(depth[band] - left.depth[band]) / left.depth[band]) <= 0.05
        pts_map, pts_base, labels, _ = truth_points(left, cal, pose)
        distance = np.hypot(pts_base[:, 0], pts_base[:, 1])
        # obstacles are marked only where stereo depth is precise enough (eye.terrain.obstacle_range)
        in_reach = (distance > 0.5) & (distance < obstacle_range(cal.fx, cal.baseline, TerrainParams()))
        truth_obstacles = cells(pts_map[in_reach & (labels >= 10) & (pts_base[:, 2] > 0.05)][:, :2])
        truth_ground = cells(pts_map[in_reach & (labels >= 1) & (labels < 10)][:, :2])
        open_ground = {c for c in truth_ground
                       if world.distance_to_obstacles((c[0] + 0.5) * 0.1, (c[1] + 0.5) * 0.1) > 0.5}
        ours = result.terrain.kind == 1
        our_obstacles = cells(np.c_[result.terrain.x[ours], result.terrain.y[ours]])
        # stereo places a point to within ~0.2 m at 5 m: an obstacle cell counts as found
        # when we marked one within two cells of it
        found_total += sum(any((c[0] + dx, c[1] + dy) in our_obstacles for dx in range(-2, 3)
                               for dy in range(-2, 3)) for c in truth_obstacles)
        truth_total += len(truth_obstacles)
        false_total += len(open_ground & our_obstacles)
        open_total += len(open_ground)
    detected, false = found_total / truth_total, false_total / open_total
    print(f"seed {seed}: {detected:.3f} of {truth_total} obstacle cells found, "
          f"{false:.4f} of {open_total} open ground cells called obstacle")
    assert detected >= 0.95
    assert false <= 0.02


def test_matcher_on_middlebury_motorcycle():
    """Real images: our matcher holds SGBM's level on Middlebury 2014 'motorcycle'."""
    left, right, truth = data.stereo_motorcycle()
    disparity = Matcher().disparity(left, right)
    valid = np.isfinite(truth)
    reported = np.isfinite(disparity) & valid
    density = reported.sum() / valid.sum()
    bad2 = float(np.mean(np.abs(disparity[reported] - truth[reported]) > 2.0))
    print(f"Middlebury motorcycle: density {density:.3f}, bad-2.0 {bad2:.3f}")
    assert density >= 0.80
    assert bad2 <= 0.10


def _roc_auc(scores: np.ndarray, positive: np.ndarray) -> float:
    order = np.argsort(scores)
    ranks = np.empty(len(scores))
    ranks[order] = np.arange(1, len(scores) + 1)
    n_pos, n_neg = positive.sum(), (~positive).sum()
    return float((ranks[positive].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def test_colour_model_learns_mud_from_slipping_and_sees_a_distant_patch():
    world = load_world("mud_field")
    scene, vehicle = Scene(world, seed=4), Vehicle(world)
    sensors = Sensors(world, vehicle, np.random.default_rng(4))
    detector, processor = HazardDetector(), EyeProcessor()
    hazards: list[tuple[float, float]] = []
    dt, travelled = 0.005, 0.0
    vehicle.set_wheel_targets(1.0, 1.0)
    for step in range(1, int(15.0 / dt) + 1):  # straight through the first mud patch (x 7..10)
        vehicle.step(dt)
        t = step * dt
        wheel = (vehicle.left.distance + vehicle.right.distance) / 2
        detector.wheels(wheel - travelled, 0.0, 0.0, dt)
        travelled = wheel
        if step % 40 == 0:  # GPS at 5 Hz
            fix = sensors.gps(t)["GPS_POSITION"]
            gx, gy = geo.latlon_to_enu(fix["Latitude"], fix["Longitude"], *world.gps_origin)
            hazards += [(h.x, h.y) for h in detector.gps(gx, gy, vehicle.pose, t) if h.kind == WHEEL_SLIP]
        if step % 50 == 0:  # the eyes at 4 Hz
            for pair in ("left", "right"):
                left, right = RIG.render_pair(scene, vehicle.pose, pair)
                processor.process(left.rgb, right.rgb, calibration(pair), vehicle.pose,
                                  np.array(hazards) if hazards else None)
    assert hazards and all(6 < x < 11 for x, _ in hazards), hazards
    # now look toward the second patch, 12-16 m away, far beyond stereo range
    pose = (vehicle.pose[0], vehicle.pose[1], math.atan2(12.5 - vehicle.pose[1], 18.5 - vehicle.pose[0]))
    left, right = RIG.render_pair(scene, pose, "left")
    result = processor.process(left.rgb, right.rgb, calibration("left"), pose, np.array(hazards))
    step = processor.params.step
    labels = left.label[::step, ::step].reshape(-1)
    depth = left.depth[::step, ::step].reshape(-1)
    cost = result.cost_image
    ground = np.isin(labels, [LABELS["grass"], LABELS["dirt"], LABELS["mud"]]) & np.isfinite(cost) & (depth > 8.0)
    positive = labels[ground] == LABELS["mud"]
    assert positive.sum() > 100 and (~positive).sum() > 100
    auc = _roc_auc(cost[ground], positive)
    print(f"distant mud AUC {auc:.3f} over {ground.sum()} ground pixels")
    assert auc >= 0.9

