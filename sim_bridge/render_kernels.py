"""The renderer's per-pixel passes over the whole image, compiled with numba.

Each does in one loop what ``render`` did in a dozen NumPy passes over the 76 800 pixels of a 320×240
image, with the same arithmetic in the same order and the same types (float32 where NumPy computed in
float32, float64 where it widened), so the images are the same to the last bit: the lock-step runs depend on
every pixel (``tests/test_render_kernels.py`` holds each pass to its NumPy formulation, bit for bit). The
kernels use only what IEEE 754 rounds exactly (``+ - * /``, ``sqrt``, comparisons), which every processor
computes alike; the one transcendental function, the angle round a solid's axis, is left to NumPy's
``arctan2`` after the kernel (``render.cylinder_surface``, ``render.capsule_surface``), because a compiled
``arctan2`` (the C library's) and NumPy's (its own SIMD code on processors with AVX-512) differ in the last
place on some processors. The texture lookup stays OpenCV's ``remap`` between the passes.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def rays_and_ground(rays, rotation, t_ground, px, py, zone_x0, zone_y0, per_metre, zone_raster):
    """The rays turned into the map frame, where each meets the ground, and the ground's zone there.

    ``rays`` N×3 float32 (optical frame), ``rotation`` 3×3 float32 (optical → map), ``t_ground`` float32 ray
    lengths to the ground (0 where none); returns the rays (float32), the ground points' x and y (float64:
    NumPy widened the float32 lengths with the camera's float64 position) and the zone index (uint8).
    """
    n = rays.shape[0]
    d = np.empty((n, 3), np.float32)
    gx = np.empty(n, np.float64)
    gy = np.empty(n, np.float64)
    zone = np.empty(n, np.uint8)
    rows, cols = zone_raster.shape
    for k in range(n):
        a0, a1, a2 = rays[k, 0], rays[k, 1], rays[k, 2]
        for i in range(3):
            d[k, i] = a0 * rotation[i, 0] + a1 * rotation[i, 1] + a2 * rotation[i, 2]
        x = px + np.float64(t_ground[k] * d[k, 0])
        y = py + np.float64(t_ground[k] * d[k, 1])
        gx[k] = x
        gy[k] = y
        zx = min(max(np.int32((x - zone_x0) * per_metre), 0), cols - 1)
        zy = min(max(np.int32((y - zone_y0) * per_metre), 0), rows - 1)
        zone[k] = zone_raster[zy, zx]
    return d, gx, gy, zone


@njit(cache=True)
def ground_and_sky(zone, texture, ground, sky, zone_colour, zone_contrast, zone_label, sky_label):
    """Each pixel's colour (N×3 float32) and label: its zone's, shaded by the texture, or the sky's (``sky``
    holds the sky colours of the pixels that are not ground, in order)."""
    n = zone.shape[0]
    colour = np.empty((n, 3), np.float32)
    label = np.empty(n, np.uint8)
    one = np.float32(1.0)
    j = 0
    for k in range(n):
        z = zone[k]
        if ground[k]:
            shade = one + zone_contrast[z] * texture[k]
            for c in range(3):
                colour[k, c] = zone_colour[z, c] * shade
            label[k] = zone_label[z]
        else:
            for c in range(3):
                colour[k, c] = sky[j, c]
            j += 1
            label[k] = sky_label
    return colour, label


@njit(cache=True)
def finish(colour, noise, t, depth_per_t):
    """The 8-bit image (noise added, clipped to 0..255) and the depth along the optical axis (NaN: sky)."""
    n = colour.shape[0]
    rgb = np.empty((n, 3), np.uint8)
    depth = np.empty(n, np.float32)
    zero, top = np.float32(0.0), np.float32(255.0)
    for k in range(n):
        for c in range(3):
            v = colour[k, c] + noise[k, c] if noise.shape[0] else colour[k, c]
            rgb[k, c] = np.uint8(min(max(v, zero), top))
        d = t[k] * depth_per_t[k]
        depth[k] = np.nan if np.isinf(d) else d
    return rgb, depth


@njit(cache=True, error_model="numpy")
def cylinder_hits(position, d, idx, t, cx, cy, radius, height, sun):
    """Rays ``d[idx]`` against an upright cylinder (side and top): where it is nearer than ``t`` (float32,
    updated), the pixels hit, the hit points relative to the cylinder's foot (x, y, z, float64: their surface
    coordinates are ``render.cylinder_surface``'s) and the sun's light on them (float64)."""
    n = idx.shape[0]
    ox, oy, oz = position[0] - cx, position[1] - cy, position[2]
    c = ox * ox + oy * oy - radius * radius
    r2 = radius * radius
    above = oz > height
    hits = np.empty(n, np.int64)
    hx_out = np.empty(n, np.float64)
    hy_out = np.empty(n, np.float64)
    hz_out = np.empty(n, np.float64)
    light = np.empty(n, np.float64)
    m = 0
    for k in range(n):
        i = idx[k]
        dx, dy, dz = d[i, 0], d[i, 1], d[i, 2]
        a = dx * dx + dy * dy  # float32, as NumPy's product of two float32 rays
        b = 2.0 * (ox * np.float64(dx) + oy * np.float64(dy))
        disc = b * b - np.float64(np.float32(4.0) * a) * c
        ts = (-b - np.sqrt(disc)) / np.float64(np.float32(2.0) * a)
        z = oz + ts * np.float64(dz)
        if not ((disc > 0) & (ts > 0) & (z >= 0) & (z <= height)):
            ts = np.inf
        if above:
            t_top = (height - oz) / np.float64(dz)
            hx, hy = ox + t_top * np.float64(dx), oy + t_top * np.float64(dy)
            if (dz < 0) and (hx * hx + hy * hy <= r2) and (t_top < ts):
                ts = t_top
        if not (ts < np.float64(t[i])):
            continue
        t[i] = np.float32(ts)
        px = position[0] + ts * np.float64(dx) - cx
        py = position[1] + ts * np.float64(dy) - cy
        pz = position[2] + ts * np.float64(dz)
        if pz >= height - 1e-6:
            n0, n1, n2 = 0.0, 0.0, 1.0
        else:
            n0, n1, n2 = px / radius, py / radius, 0.0
        hx_out[m], hy_out[m], hz_out[m] = px, py, pz
        lit = n0 * sun[0] + n1 * sun[1] + n2 * sun[2]
        light[m] = 0.55 + 0.45 * min(max(lit, 0.0), 1.0)
        hits[m] = i
        m += 1
    return hits[:m], hx_out[:m], hy_out[:m], hz_out[:m], light[:m]


@njit(cache=True)
def paint(colour, label, hits, light, texture, base, kind_label):
    """``colour[hits] = base * (light * texture)`` (float64 products stored as float32), ``label[hits]``, in
    the order of ``hits``: where two solids hit one pixel the later, nearer one's colour stays. ``base``
    (float32 RGB) and ``kind_label`` are per hit."""
    for k in range(hits.shape[0]):
        i = hits[k]
        shade = light[k] * np.float64(texture[k])
        for c in range(3):
            colour[i, c] = np.float32(np.float64(base[k, c]) * shade)
        label[i] = kind_label[k]


@njit(cache=True, error_model="numpy")
def capsule_hits(position, d, idx, t, a3, ba, oc_a, oc_b, baba, baoa, qc, cc_a, cc_b, radius, side, sqrt_baba,
                 sun):
    """Rays ``d[idx]`` against a capsule lying on the ground (Quilez's formula), as :func:`cylinder_hits`: the
    pixels hit, the distance along the axis (float64), the two arguments of the angle round it (``arctan2(y,
    x)``, taken by ``render.capsule_surface``) and the light.

    The scalars that NumPy took as dot products of 3-vectors (``baba``, ``baoa``, ``qc``, ``cc_a``, ``cc_b``,
    ``side``) come from the caller, computed as NumPy computes them, so every hit is NumPy's.
    """
    n = idx.shape[0]
    oa = position - a3
    hits = np.empty(n, np.int64)
    su = np.empty(n, np.float64)
    angle_y = np.empty(n, np.float64)
    angle_x = np.empty(n, np.float64)
    light = np.empty(n, np.float64)
    m = 0
    for k in range(n):
        i = idx[k]
        d0, d1, d2 = np.float64(d[i, 0]), np.float64(d[i, 1]), np.float64(d[i, 2])
        bard = d0 * ba[0] + d1 * ba[1] + d2 * ba[2]
        rdoa = d0 * oa[0] + d1 * oa[1] + d2 * oa[2]
        qa = baba - bard * bard
        qb = baba * rdoa - baoa * bard
        h = qb * qb - qa * qc
        t_body = (-qb - np.sqrt(h)) / qa
        y = baoa + t_body * bard
        ts = np.inf
        if (h >= 0) & (t_body > 0) & (y > 0) & (y < baba):
            ts = t_body
        else:
            if y <= 0:
                cb = d0 * oc_a[0] + d1 * oc_a[1] + d2 * oc_a[2]
                ch = cb * cb - cc_a
            elif y >= baba:
                cb = d0 * oc_b[0] + d1 * oc_b[1] + d2 * oc_b[2]
                ch = cb * cb - cc_b
            else:
                ch = -1.0
                cb = 0.0
            t_cap = -cb - np.sqrt(ch)
            if (h >= 0) & (ch > 0) & (t_cap > 0):
                ts = t_cap
        if not (ts < np.float64(t[i])):
            continue
        t[i] = np.float32(ts)
        p0 = position[0] + ts * d0
        p1 = position[1] + ts * d1
        p2 = position[2] + ts * d2
        along = ((p0 - a3[0]) * ba[0] + (p1 - a3[1]) * ba[1] + (p2 - a3[2]) * ba[2]) / baba
        along = min(max(along, 0.0), 1.0)
        r0 = p0 - (a3[0] + along * ba[0])
        r1 = p1 - (a3[1] + along * ba[1])
        r2 = p2 - (a3[2] + along * ba[2])
        n0, n1, n2 = r0 / radius, r1 / radius, r2 / radius
        lit = n0 * sun[0] + n1 * sun[1] + n2 * sun[2]
        light[m] = 0.55 + 0.45 * min(max(lit, 0.0), 1.0)
        su[m] = along * sqrt_baba
        angle_y[m], angle_x[m] = r2, r0 * side[0] + r1 * side[1] + r2 * side[2]
        hits[m] = i
        m += 1
    return hits[:m], su[:m], angle_y[:m], angle_x[:m], light[:m]
