"""The renderer's compiled passes give, bit for bit, what their NumPy formulation gives: the lock-step runs
depend on every pixel, so "about the same" would be another run."""

from __future__ import annotations

import numpy as np
import pytest

from sim_bridge import render, render_kernels
from sim_bridge.cameras import CameraRig, RigParams
from sim_bridge.world import load_world

POSES = [(0.0, 0.0, 0.0), (4.5, 1.2, 0.4), (9.0, -0.6, -0.3), (2.0, 3.0, 2.5), (-3.0, 7.5, -2.0), (12.0, 0.0, 3.1)]


def _numpy_ground(scene, camera, position, rotation):
    """The ground pass as NumPy computes it (float32 rays, float64 ground points, a zone per pixel)."""
    rays, r = camera.rays, rotation.astype(np.float32)
    d = np.empty_like(rays)
    for i in range(3):
        d[:, i] = rays[:, 0] * r[i, 0] + rays[:, 1] * r[i, 1] + rays[:, 2] * r[i, 2]
    _, ground, sky, tg = camera.ground_geometry(rotation[2], position[2])
    gx = position[0] + tg * d[:, 0]
    gy = position[1] + tg * d[:, 1]
    zx = np.clip(((gx - scene.zone_origin[0]) * (1 / scene.zone_res)).astype(np.int32), 0,
                 scene.zone_raster.shape[1] - 1)
    zy = np.clip(((gy - scene.zone_origin[1]) * (1 / scene.zone_res)).astype(np.int32), 0,
                 scene.zone_raster.shape[0] - 1)
    zone = scene.zone_raster[zy, zx]
    shade = 1.0 + scene.zone_contrast[zone] * scene.texture(gx, gy)
    colour = np.take(scene.zone_colour, zone, axis=0) * shade[:, None]
    colour[~ground] = sky
    label = scene.zone_label[zone]
    label[~ground] = render.LABELS["sky"]
    return d, gx, gy, zone, colour, label


@pytest.mark.parametrize("world", ["cul_de_sac", "forest", "mud_field"])
def test_the_ground_pass_is_numpy_s_to_the_last_bit(world):
    scene, rig = render.Scene(load_world(world), 0), CameraRig(RigParams())
    camera = rig.camera
    for x, y, yaw in POSES:
        for pair in ("left", "right"):
            rotation = render.rot_z(yaw) @ rig.mount_rotation(pair)
            position = np.array([x, y, 0.0]) + render.rot_z(yaw) @ rig.camera_position(pair, "left")
            d, gx, gy, zone, colour, label = _numpy_ground(scene, camera, position, rotation)
            _, ground, sky, tg = camera.ground_geometry(rotation[2], position[2])
            d2, gx2, gy2, zone2 = render_kernels.rays_and_ground(
                camera.rays, rotation.astype(np.float32), tg, float(position[0]), float(position[1]),
                float(scene.zone_origin[0]), float(scene.zone_origin[1]), float(1 / scene.zone_res),
                scene.zone_raster)
            colour2, label2 = render_kernels.ground_and_sky(zone2, scene.texture(gx2, gy2), ground, sky,
                                                            scene.zone_colour, scene.zone_contrast,
                                                            scene.zone_label, np.uint8(render.LABELS["sky"]))
            for ours, theirs in ((d2, d), (gx2, gx), (gy2, gy), (zone2, zone), (colour2, colour), (label2, label)):
                assert ours.dtype == theirs.dtype and np.array_equal(ours, theirs)


def test_finishing_adds_the_noise_clips_and_marks_the_sky_as_numpy_does():
    rng = np.random.default_rng(3)
    colour = rng.uniform(-20, 280, (5000, 3)).astype(np.float32)
    noise = rng.standard_normal((5000, 3)).astype(np.float32) * np.float32(3)
    t = rng.uniform(0.1, 60, 5000).astype(np.float32)
    t[::7] = np.inf
    per_t = rng.uniform(0.8, 1.0, 5000).astype(np.float32)
    for with_noise in (noise, np.zeros((0, 3), np.float32)):
        expected = colour + with_noise if len(with_noise) else colour.copy()
        np.clip(expected, 0, 255, out=expected)
        depth = t * per_t
        depth[np.isinf(depth)] = np.nan
        rgb, depth2 = render_kernels.finish(colour, with_noise, t, per_t)
        assert np.array_equal(rgb, expected.astype(np.uint8))
        assert np.array_equal(depth2, depth, equal_nan=True) and depth2.dtype == np.float32
