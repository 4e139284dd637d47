"""The renderer's per-pixel passes over the whole image, compiled with numba.

Each does in one loop what ``render`` did in a dozen NumPy passes over the 76 800 pixels of a 320×240
image, with the same arithmetic in the same order and the same types (float32 where NumPy computed in
float32, float64 where it widened), so the images are the same to the last bit: the lock-step runs depend on
every pixel (``tests/test_render_kernels.py`` compares frames with the NumPy renderer's hashes). The texture
lookup stays OpenCV's ``remap`` between the passes.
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
