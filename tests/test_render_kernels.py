"""The renderer's compiled passes give, bit for bit, what their NumPy formulation gives, and so does a whole
frame (the bytes a camera publishes) on every shipped world: the lock-step runs depend on every pixel, so
"about the same" would be another run. Both sides run on the processor at hand, with the same NumPy: the
kernels use only exactly rounded arithmetic and leave ``arctan2`` to NumPy, so the equality holds on any
processor (docs/architecture.md#repeatable-runs says what differs between processors)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_bridge import render, render_kernels
from sim_bridge.cameras import CameraRig, RigParams
from sim_bridge.render import _capsule_terms, _dot, split_solids
from sim_bridge.world import Log, Round, load_world, shipped_worlds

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


# --- the NumPy formulation of the cylinder and capsule passes, as the renderer computed them before its
# --- kernels: the definition the kernels are held to

def _numpy_cylinder(o, d, solid) -> np.ndarray:
    """Ray length to an upright cylinder (side or top), inf where missed."""
    ox, oy = o[0] - solid.x, o[1] - solid.y
    dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
    a = dx * dx + dy * dy
    b = 2 * (ox * dx + oy * dy)
    c = ox * ox + oy * oy - solid.radius ** 2
    disc = b * b - 4 * a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        t_side = (-b - np.sqrt(disc)) / (2 * a)
    z = o[2] + t_side * dz
    t = np.where((disc > 0) & (t_side > 0) & (z >= 0) & (z <= solid.height), t_side, np.inf)
    if o[2] > solid.height:
        with np.errstate(divide="ignore", invalid="ignore"):
            t_top = (solid.height - o[2]) / dz
        hx, hy = ox + t_top * dx, oy + t_top * dy
        top = (dz < 0) & (hx * hx + hy * hy <= solid.radius ** 2) & (t_top < t)
        t[top] = t_top[top]
    return t


def _numpy_cylinder_surface(p, solid):
    px, py, pz = p[:, 0] - solid.x, p[:, 1] - solid.y, p[:, 2]
    top = pz >= solid.height - 1e-6
    normal = np.stack([px / solid.radius, py / solid.radius, np.zeros_like(px)], -1)
    normal[top] = (0, 0, 1)
    su = np.where(top, px, np.arctan2(py, px) * solid.radius)
    sv = np.where(top, py, pz)
    return normal, su, sv


def _numpy_capsule(o, d, solid):
    """Ray vs capsule lying on the ground (Quilez's formula), unit rays."""
    a3 = np.array([solid.start[0], solid.start[1], solid.radius])
    b3 = np.array([solid.end[0], solid.end[1], solid.radius])
    r = solid.radius
    ba = b3 - a3
    oa = o - a3
    baba = ba @ ba
    bard = _dot(d, ba)
    baoa = oa @ ba
    rdoa = _dot(d, oa)
    oaoa = oa @ oa
    qa = baba - bard * bard
    qb = baba * rdoa - baoa * bard
    qc = baba * oaoa - baoa * baoa - r * r * baba
    h = qb * qb - qa * qc
    t = np.full(len(d), np.inf)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_body = (-qb - np.sqrt(h)) / qa
    y = baoa + t_body * bard
    body = (h >= 0) & (t_body > 0) & (y > 0) & (y < baba)
    t[body] = t_body[body]
    for end, select in ((a3, ~body & (y <= 0)), (b3, ~body & (y >= baba))):
        oc = o - end
        cb = _dot(d, oc)
        cc = oc @ oc - r * r
        ch = cb * cb - cc
        with np.errstate(invalid="ignore"):
            t_cap = -cb - np.sqrt(ch)
        cap = select & (h >= 0) & (ch > 0) & (t_cap > 0)
        t[cap] = t_cap[cap]
    return t


def _numpy_capsule_surface(p, solid):
    a3 = np.array([solid.start[0], solid.start[1], solid.radius])
    ba = np.array([solid.end[0], solid.end[1], solid.radius]) - a3
    baba = ba @ ba
    along = np.clip(_dot(p - a3, ba) / baba, 0.0, 1.0)
    radial = p - (a3 + along[:, None] * ba)
    normal = radial / solid.radius
    side = np.cross(ba / math.sqrt(baba), [0, 0, 1.0])
    angle = np.arctan2(radial[:, 2], _dot(radial, side))
    return normal, along * math.sqrt(baba), angle * solid.radius




def _numpy_solid(position, d, idx, t, solid):
    """What the renderer's loop did for one solid: the hits, their surface coordinates and light, and ``t``."""
    if isinstance(solid, Round):
        ts = _numpy_cylinder(position, d[idx], solid)
    else:
        ts = _numpy_capsule(position, d[idx], solid)
    closer = ts < t[idx]
    hit = idx[closer]
    t[hit] = ts[closer]
    p = position + ts[closer][:, None] * d[hit]
    normal, su, sv = _numpy_cylinder_surface(p, solid) if isinstance(solid, Round) else \
        _numpy_capsule_surface(p, solid)
    light = 0.55 + 0.45 * np.clip(_dot(normal, render.SUN), 0.0, 1.0)
    return hit, su, sv, light


@pytest.mark.parametrize("world", ["cul_de_sac", "forest"])
def test_the_cylinder_and_capsule_passes_are_numpy_s_to_the_last_bit(world):
    rig = CameraRig(RigParams())
    camera = rig.camera
    solids = [s for s in split_solids(load_world(world).obstacles) if isinstance(s, (Round, Log))]
    compared = 0
    for x, y, yaw in POSES:
        rotation = render.rot_z(yaw) @ rig.mount_rotation("left")
        position = np.array([x, y, 0.0]) + render.rot_z(yaw) @ rig.camera_position("left", "left")
        d, *_ = render_kernels.rays_and_ground(camera.rays, rotation.astype(np.float32),
                                               camera.ground_geometry(rotation[2], position[2])[3],
                                               float(position[0]), float(position[1]), 0.0, 0.0, 1.0,
                                               np.zeros((1, 1), np.uint8))
        t_numpy = camera.ground_geometry(rotation[2], position[2])[0].copy()
        t_kernel = t_numpy.copy()
        idx = np.arange(len(d))
        for solid in solids:
            expected = _numpy_solid(position, d, idx, t_numpy, solid)
            if isinstance(solid, Round):
                hit, hx, hy, hz, light = render_kernels.cylinder_hits(
                    position, d, idx, t_kernel, float(solid.x), float(solid.y), float(solid.radius),
                    float(solid.height), render.SUN)
                got = (hit, *render.cylinder_surface(hx, hy, hz, solid.radius, solid.height), light)
            else:
                hit, along, angle_y, angle_x, light = render_kernels.capsule_hits(
                    position, d, idx, t_kernel, *_capsule_terms(position, solid), render.SUN)
                got = (hit, *render.capsule_surface(along, angle_y, angle_x, solid.radius), light)
            for ours, theirs in zip(got, expected, strict=True):
                assert np.array_equal(ours, theirs)
            assert np.array_equal(t_kernel, t_numpy)
            compared += len(expected[0])
    assert compared > 1000, "the poses see the solids"


def _numpy_frame(scene, camera, position, rotation):
    """A whole noiseless frame as the NumPy formulation renders it: the ground, each solid in its order over
    its screen box (rocks by the renderer's own NumPy prism), textured and lit, and the finishing pass."""
    k = camera.k
    d, _, _, _, colour, label = _numpy_ground(scene, camera, position, rotation)
    t = camera.ground_geometry(rotation[2], position[2])[0].copy()
    for index, (u0, u1, v0, v1) in render._screen_boxes(scene, camera, position, rotation):
        solid = scene.solids[index]
        idx = (np.arange(v0, v1 + 1)[:, None] * k.width + np.arange(u0, u1 + 1)[None, :]).reshape(-1)
        if isinstance(solid, (Round, Log)):
            hit, su, sv, light = _numpy_solid(position, d, idx, t, solid)
        else:
            ts, normals, sus, svs = render._intersect_prism(position, d[idx], solid)
            closer = ts < t[idx]
            hit = idx[closer]
            t[hit] = ts[closer]
            su, sv = sus[closer], svs[closer]
            light = 0.55 + 0.45 * np.clip(_dot(normals[closer], render.SUN), 0.0, 1.0)
        if not len(hit):
            continue
        phase = render.texture_phases(index * 1.37)
        tex = np.float32(1.0) + np.float32(render.TEXTURE_CONTRAST[solid.kind]) * scene.texture(su, sv, phase)
        base = np.array(render.OBSTACLE_COLOURS[solid.kind], np.float32).astype(np.float64)
        colour[hit] = (base[None, :] * (light * tex.astype(np.float64))[:, None]).astype(np.float32)
        label[hit] = render.LABELS[solid.kind]
    rgb = np.clip(colour, 0, 255).astype(np.uint8)
    depth = t * camera.depth_per_t
    depth[np.isinf(depth)] = np.nan
    return rgb.reshape(k.height, k.width, 3), depth.reshape(k.height, k.width), label.reshape(k.height, k.width)


@pytest.mark.parametrize("world", shipped_worlds())
def test_a_whole_frame_is_the_numpy_formulation_s_to_the_last_byte(world):
    scene, rig = render.Scene(load_world(world), 0), CameraRig(RigParams())
    camera = rig.camera
    solid_pixels = 0
    for x, y, yaw in POSES:
        for pair in ("left", "right"):
            rotation = render.rot_z(yaw) @ rig.mount_rotation(pair)
            position = np.array([x, y, 0.0]) + render.rot_z(yaw) @ rig.camera_position(pair, "left")
            frame = render.render(scene, camera, position, rotation)
            rgb, depth, label = _numpy_frame(scene, camera, position, rotation)
            assert frame.rgb.tobytes() == rgb.tobytes()
            assert frame.label.tobytes() == label.tobytes()
            assert np.array_equal(frame.depth, depth, equal_nan=True) and frame.depth.dtype == depth.dtype
            solid_pixels += int(np.count_nonzero(label >= render.LABELS["tree"]))
    assert solid_pixels > 1000, "the poses see the solids"
