"""Camera rendering by ray casting against the world's simple solids.

Every obstacle of a world file is a simple solid: trees and bushes are
upright cylinders, logs are capsules lying on the ground, rocks are upright
prisms. So a pixel's colour is found exactly by intersecting its ray with the
ground plane and with the few solids whose screen-space box covers it — no
mesh, no GPU. Surfaces are textured by their own coordinates (the ground by
world position, a trunk by angle and height), so both cameras of a stereo
pair see the same texture at the same place and block matching works; the
base colours (grass, dirt, mud, bark, leaves, rock) are what a colour
classifier can learn from.

``render`` returns the RGB image, the true depth along the optical axis
(NaN for sky) and a label image (``LABELS``) for evaluation.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import cv2
import numpy as np

from sim_bridge.world import Log, Round, World

LABELS = {"sky": 0, "grass": 1, "dirt": 2, "mud": 3, "tree": 10, "log": 11, "rock": 12, "bush": 13}
GROUND_COLOURS = {"grass": (72, 118, 42), "dirt": (128, 98, 68), "mud": (78, 60, 44)}
OBSTACLE_COLOURS = {"tree": (92, 62, 42), "log": (120, 92, 64), "rock": (128, 126, 120), "bush": (34, 74, 52)}
TEXTURE_CONTRAST = {"grass": 0.55, "dirt": 0.45, "mud": 0.25, "tree": 0.6, "log": 0.55, "rock": 0.5, "bush": 0.7}
SKY_TOP, SKY_HORIZON = np.array([120, 160, 215], np.float32), np.array([200, 215, 230], np.float32)
SUN = np.array([0.4, 0.3, 0.87]) / np.linalg.norm([0.4, 0.3, 0.87])
MAX_RANGE_M = 60.0
_TEXTURE_SIZE = 1024
_TEXEL_M = 0.02  # finest octave; coarser octaves are 4x and 16x this
_BAKED_SIZE = 4096  # one tile of 81.92 m holding all three octaves


def _noise_texture(rng: np.random.Generator, size: int = _TEXTURE_SIZE) -> np.ndarray:
    """Tileable smooth noise in [-1, 1], one channel."""
    noise = rng.standard_normal((size, size)).astype(np.float32)
    pad = 8  # blur a wrapped copy so the texture stays seamless when tiled
    noise = cv2.GaussianBlur(np.pad(noise, pad, mode="wrap"), (0, 0), 1.2)[pad:-pad, pad:-pad]
    noise /= 3.0 * noise.std()
    return np.clip(noise, -1.0, 1.0)


# Row-wise products spelled out: numpy hands ``N×3 @ 3`` to BLAS, whose idle
# worker threads spin and cost a whole core in a process that renders 16
# images a second.
def _dot(a: np.ndarray, v) -> np.ndarray:
    return a[:, 0] * v[0] + a[:, 1] * v[1] + a[:, 2] * v[2]


def _texture_cache() -> Path:
    return Path(os.environ.get("LAGR_CACHE", Path.home() / ".cache" / "lagr")) / "textures"


def baked_texture(seed: int) -> np.ndarray:
    """The scene's texture tile for ``seed``, from a cache outside the checkout when it has been made before.

    Making it takes half a second, all of it on a simulator's start-up path; reading it back, milliseconds.
    The tile is a pure function of the seed, so the cached one is the same bytes.
    """
    path = _texture_cache() / f"baked-{_BAKED_SIZE}-{seed}.npy"
    try:
        tile = np.load(path)
        if tile.shape == (_BAKED_SIZE, _BAKED_SIZE) and tile.dtype == np.uint8:
            return tile
    except (OSError, ValueError):
        pass
    tile = _baked_texture(np.random.default_rng(seed))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(f".{os.getpid()}.tmp")
        with open(partial, "wb") as fh:
            np.save(fh, tile)
        partial.replace(path)  # whole or not at all: another simulator may be reading it
    except OSError:
        pass  # no cache: made again next time
    return tile


def _baked_texture(rng: np.random.Generator) -> np.ndarray:
    """Three octaves of tileable noise (2, 8 and 32 cm texels) baked into one uint8 tile.

    Baking them lets a surface be textured with one remap instead of three;
    the tile repeats every 81.92 m, farther than any camera resolves it.
    """
    fine = np.tile(_noise_texture(rng), (4, 4))
    medium = cv2.resize(_noise_texture(rng, _BAKED_SIZE // 4), (_BAKED_SIZE, _BAKED_SIZE),
                        interpolation=cv2.INTER_LINEAR)
    coarse = cv2.resize(_noise_texture(rng, _BAKED_SIZE // 16), (_BAKED_SIZE, _BAKED_SIZE),
                        interpolation=cv2.INTER_LINEAR)
    total = 0.6 * (fine + 0.55 * medium + 0.3 * coarse)
    return np.clip(128.0 + 128.0 * total, 0, 255).astype(np.uint8)


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


# optical axes (x right, y down, z forward) expressed in a forward-left-up body frame
OPTICAL_IN_BODY = np.array([[0, 0, 1.0], [-1, 0, 0], [0, -1, 0]])


@dataclass(frozen=True)
class Intrinsics:
    width: int
    height: int
    fx: float

    @property
    def cx(self) -> float:
        return (self.width - 1) / 2.0

    @property
    def cy(self) -> float:
        return (self.height - 1) / 2.0

    @classmethod
    def from_hfov(cls, width: int, height: int, hfov_deg: float) -> Intrinsics:
        return cls(width, height, (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0))


@cache
def _kernels():
    """The compiled passes, imported on first use: importing numba takes 0.3 s, which the simulator should
    spend after its router listens (it makes a ``Scene`` then), not before."""
    from sim_bridge import render_kernels

    return render_kernels


class Scene:
    """A world prepared for ray casting: solids as arrays, ground textures."""

    def __init__(self, world: World, seed: int = 0) -> None:
        self.world = world
        self.baked = baked_texture(seed + 7919)
        _kernels()
        self.solids = split_solids(world.obstacles)
        boxes = [_solid_box(solid) for solid in self.solids]
        self.corners = np.array(
            [np.vstack([np.c_[fp, np.zeros(4)], np.c_[fp, np.full(4, h)]]) for fp, h in boxes]
        ).reshape(-1, 8, 3) if boxes else np.zeros((0, 8, 3))
        # zone raster at 0.1 m: index into ZONE_ORDER
        b = world.bounds
        self.zone_res = 0.1
        self.zone_origin = (b.xmin, b.ymin)
        nx = int(math.ceil((b.xmax - b.xmin) / self.zone_res)) + 1
        ny = int(math.ceil((b.ymax - b.ymin) / self.zone_res)) + 1
        self.zone_order = ("grass", "dirt", "mud")
        raster = np.zeros((ny, nx), np.uint8)
        for zone in world.zones:
            pts = np.array(
                [[(x - b.xmin) / self.zone_res, (y - b.ymin) / self.zone_res] for x, y in zone.polygon], np.int32
            )
            cv2.fillPoly(raster, [pts], self.zone_order.index(zone.kind))
        self.zone_raster = raster
        self.zone_colour = np.array([GROUND_COLOURS[k] for k in self.zone_order], np.float32)
        self.zone_contrast = np.array([TEXTURE_CONTRAST[k] for k in self.zone_order], np.float32)
        self.zone_label = np.array([LABELS[k] for k in self.zone_order], np.uint8)

    def texture(self, u: np.ndarray, v: np.ndarray, phase: float | np.ndarray = 0.0) -> np.ndarray:
        """Multi-octave noise in about [-1, 1] at surface coordinates (u, v) metres, shifted by ``phase``
        (one for all samples, or one each: :func:`texture_phases`)."""
        n = u.size
        # remap wants 2-D maps of fewer than 32767 rows: fold the samples into rows of 512
        rows = -(-n // 512)
        scale = np.float32(1 / _TEXEL_M)
        phase_u, phase_v = texture_phases(phase) if np.isscalar(phase) else phase
        # the samples into zero-padded rows of 512 (np.pad costs more than the remap for a small solid)
        mu, mv = np.zeros(rows * 512, np.float32), np.zeros(rows * 512, np.float32)
        np.multiply(u.reshape(-1).astype(np.float32, copy=False) + phase_u, scale, out=mu[:n])
        np.multiply(v.reshape(-1).astype(np.float32, copy=False) - phase_v, scale, out=mv[:n])
        sampled = cv2.remap(self.baked, mu.reshape(rows, 512), mv.reshape(rows, 512), cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_WRAP)
        return (sampled.reshape(-1)[:n].astype(np.float32) - np.float32(128.0)) * np.float32(1 / 128.0)


def texture_phases(phase: float) -> tuple[np.float32, np.float32]:
    """The shifts of a surface's texture in u and v for its ``phase`` (each solid has its own)."""
    return np.float32(phase), np.float32(phase * 0.7)


class Camera:
    """One rectified pinhole camera's rays, prepared once."""

    def __init__(self, intrinsics: Intrinsics) -> None:
        self.k = intrinsics
        u, v = np.meshgrid(np.arange(intrinsics.width, dtype=float), np.arange(intrinsics.height, dtype=float))
        rays = np.stack([(u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fx, np.ones_like(u)], -1)
        norm = np.linalg.norm(rays, axis=-1, keepdims=True)
        self.rays = (rays / norm).reshape(-1, 3)  # unit rays, optical frame
        self.depth_per_t = (1.0 / norm).reshape(-1).astype(np.float32)  # optical z of a unit ray
        self.row_fraction = (v / max(1, intrinsics.height - 1)).reshape(-1).astype(np.float32)
        self.rays = self.rays.astype(np.float32)
        self._ground_cache: dict = {}
        self._noise_pool: np.ndarray | None = None

    def ground_geometry(self, rotation_z_row: np.ndarray, height: float):
        """Ray length to the ground, ground mask and sky colours.

        They depend only on the camera's height and on how its rays tilt (the
        bottom row of its rotation), not on where the robot is or which way it
        faces, so they are computed once per mount and cached.
        """
        key = (np.round(rotation_z_row, 9).tobytes(), round(float(height), 9))
        cached = self._ground_cache.get(key)
        if cached is None:
            dz = self.rays.astype(np.float64) @ rotation_z_row
            horizontal = np.sqrt(np.maximum(0.0, 1.0 - dz * dz))
            with np.errstate(divide="ignore"):
                t = -height / np.minimum(dz, -1e-9)
            ground = (dz < -1e-6) & (t * horizontal < MAX_RANGE_M)
            t[~ground] = np.inf
            frac = self.row_fraction[~ground][:, None]
            sky = (SKY_TOP * (1 - frac) + SKY_HORIZON * frac).astype(np.float32)
            cached = (t.astype(np.float32), ground, sky, np.where(ground, t, 0.0).astype(np.float32))
            if len(self._ground_cache) > 16:
                self._ground_cache.clear()
            self._ground_cache[key] = cached
        return cached

    def pixel_noise(self, rng: np.random.Generator, sigma: float) -> np.ndarray:
        """Sensor noise for one image: a random window of a pre-drawn pool."""
        size = self.k.width * self.k.height * 3
        if self._noise_pool is None:
            self._noise_pool = rng.standard_normal(size * 4, dtype=np.float32)
        offset = int(rng.integers(0, size * 3))
        return (self._noise_pool[offset:offset + size] * sigma).reshape(-1, 3)


def _solid_box(solid) -> tuple[np.ndarray, float]:
    """Footprint box corners (4×2) and height of a solid."""
    if isinstance(solid, Round):
        r = solid.radius
        xs, ys, h = (solid.x - r, solid.x + r), (solid.y - r, solid.y + r), solid.height
    elif isinstance(solid, Log):
        r = solid.radius
        xs = (min(solid.start[0], solid.end[0]) - r, max(solid.start[0], solid.end[0]) + r)
        ys = (min(solid.start[1], solid.end[1]) - r, max(solid.start[1], solid.end[1]) + r)
        h = 2 * r
    else:
        poly = np.array(solid.polygon)
        xs, ys, h = (poly[:, 0].min(), poly[:, 0].max()), (poly[:, 1].min(), poly[:, 1].max()), solid.height
    return np.array([[xs[0], ys[0]], [xs[1], ys[0]], [xs[1], ys[1]], [xs[0], ys[1]]]), h


def _capsule_terms(o, solid) -> tuple:
    """What ``render_kernels.capsule_hits`` takes of a capsule seen from ``o``, the dot products of
    3-vectors computed as NumPy computes them (``@``), so that its hits are the NumPy formulation's."""
    a3 = np.array([solid.start[0], solid.start[1], solid.radius])
    b3 = np.array([solid.end[0], solid.end[1], solid.radius])
    r = solid.radius
    ba = b3 - a3
    oa = o - a3
    baba = ba @ ba
    baoa = oa @ ba
    oaoa = oa @ oa
    qc = baba * oaoa - baoa * baoa - r * r * baba
    ob = o - b3
    side = np.cross(ba / math.sqrt(baba), [0, 0, 1.0])
    return (a3, ba, oa, ob, float(baba), float(baoa), float(qc), float(oaoa - r * r), float(ob @ ob - r * r),
            float(r), side, math.sqrt(baba))


def cylinder_surface(hx: np.ndarray, hy: np.ndarray, hz: np.ndarray, radius: float, height: float):
    """The surface coordinates (u, v) of hits on an upright cylinder, from the hit points relative to its foot
    (``render_kernels.cylinder_hits``): x, y on the top, arc length and height on the side. The angle is
    NumPy's ``arctan2``, the same function on every path, so a frame does not depend on which one ran."""
    top = hz >= height - 1e-6
    return np.where(top, hx, np.arctan2(hy, hx) * radius), np.where(top, hy, hz)


def capsule_surface(along: np.ndarray, angle_y: np.ndarray, angle_x: np.ndarray,
                    radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The arc coordinate round a capsule's axis of its hits (``render_kernels.capsule_hits``), by NumPy's
    ``arctan2`` (as :func:`cylinder_surface`)."""
    return along, np.arctan2(angle_y, angle_x) * radius


def _intersect_prism(o, d, solid):
    """Ray vs upright polygonal prism (sides and top)."""
    poly = np.array(solid.polygon, dtype=np.float64)
    n = len(poly)
    t = np.full(len(d), np.inf)
    su = np.zeros(len(d))
    sv = np.zeros(len(d))
    normal = np.zeros((len(d), 3))
    dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
    perimeter = 0.0
    for i in range(n):
        p0, p1 = poly[i], poly[(i + 1) % n]
        e = p1 - p0
        length = math.hypot(*e)
        denom = dx * e[1] - dy * e[0]
        w = p0 - o[:2]
        with np.errstate(divide="ignore", invalid="ignore"):
            te = (w[0] * e[1] - w[1] * e[0]) / denom
            s = (w[0] * dy - w[1] * dx) / denom
        z = o[2] + te * dz
        hit = (te > 0) & (s >= 0) & (s <= 1) & (z >= 0) & (z <= solid.height) & (te < t)
        t[hit] = te[hit]
        su[hit] = perimeter + s[hit] * length
        sv[hit] = z[hit]
        outward = np.array([e[1], -e[0], 0.0]) / length
        normal[hit] = outward if (outward[:2] @ (poly.mean(0) - p0)) < 0 else -outward
        perimeter += length
    if o[2] > solid.height:
        with np.errstate(divide="ignore", invalid="ignore"):
            t_top = (solid.height - o[2]) / dz
        hx, hy = o[0] + t_top * dx, o[1] + t_top * dy
        inside = np.zeros(len(d), bool)
        for i in range(n):
            (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % n]
            with np.errstate(divide="ignore", invalid="ignore"):
                crosses = ((y1 > hy) != (y2 > hy)) & (hx < x1 + (hy - y1) * (x2 - x1) / (y2 - y1))
            inside ^= crosses
        top = (dz < 0) & inside & (t_top < t)
        t[top] = t_top[top]
        su[top], sv[top] = hx[top], hy[top]
        normal[top] = (0, 0, 1)
    return t, normal, su, sv


@dataclass
class Frame:
    rgb: np.ndarray  # H×W×3 uint8
    depth: np.ndarray  # H×W float32, metres along the optical axis, NaN for sky
    label: np.ndarray  # H×W uint8, LABELS


_NEAR = 0.05
_NO_NOISE = np.zeros((0, 3), np.float32)
_BOX_EDGES = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)]


def screen_box(camera: Camera, corners: np.ndarray, position: np.ndarray, rotation: np.ndarray):
    """Pixel box (u0, u1, v0, v1) covering a 3-D box, clipped at the near plane; None if unseen."""
    k = camera.k
    local = (corners - position) @ rotation
    front = local[:, 2] > _NEAR
    if not front.any():
        return None
    points = [local[front]]
    if not front.all():
        for a, b in _BOX_EDGES:
            if front[a] != front[b]:
                f = (_NEAR - local[a, 2]) / (local[b, 2] - local[a, 2])
                points.append((local[a] + f * (local[b] - local[a]))[None, :])
    pts = np.vstack(points)
    u = k.fx * pts[:, 0] / pts[:, 2] + k.cx
    v = k.fx * pts[:, 1] / pts[:, 2] + k.cy
    u0, u1 = int(max(0, math.floor(u.min()))), int(min(k.width - 1, math.ceil(u.max())))
    v0, v1 = int(max(0, math.floor(v.min()))), int(min(k.height - 1, math.ceil(v.max())))
    if u0 > u1 or v0 > v1:
        return None
    return u0, u1, v0, v1


def split_solids(solids, max_length: float = 3.0) -> list:
    """Long logs as chains of short capsules: the same surface, tighter screen boxes."""
    out = []
    for solid in solids:
        if isinstance(solid, Log):
            (x0, y0), (x1, y1) = solid.start, solid.end
            pieces = max(1, int(math.ceil(math.hypot(x1 - x0, y1 - y0) / max_length)))
            for i in range(pieces):
                a, b = i / pieces, (i + 1) / pieces
                out.append(Log((x0 + a * (x1 - x0), y0 + a * (y1 - y0)), (x0 + b * (x1 - x0), y0 + b * (y1 - y0)),
                               solid.radius))
        else:
            out.append(solid)
    return out


def _paint_solids(scene: Scene, colour: np.ndarray, label: np.ndarray, hits: list[tuple], kernels) -> None:
    """The solids' hits textured in one lookup and painted in one pass, in the solids' order (a pixel two
    solids hit keeps the later, nearer one's colour, as painting each in turn did)."""
    solids = [scene.solids[index] for index, *_ in hits]
    counts = [len(hit) for _, hit, *_ in hits]
    phases = [texture_phases(index * 1.37) for index, *_ in hits]
    su = np.concatenate([h[2] for h in hits])
    sv = np.concatenate([h[3] for h in hits])
    phase_u = np.repeat(np.array([p[0] for p in phases], np.float32), counts)
    phase_v = np.repeat(np.array([p[1] for p in phases], np.float32), counts)
    contrast = np.repeat(np.array([TEXTURE_CONTRAST[s.kind] for s in solids], np.float32), counts)
    tex = np.float32(1.0) + contrast * scene.texture(su, sv, (phase_u, phase_v))
    base = np.repeat(np.array([OBSTACLE_COLOURS[s.kind] for s in solids], np.float32), counts, axis=0)
    kinds = np.repeat(np.array([LABELS[s.kind] for s in solids], np.uint8), counts)
    kernels.paint(colour, label, np.concatenate([h[1] for h in hits]), np.concatenate([h[4] for h in hits]), tex,
                  base, kinds)


def _screen_boxes(scene: Scene, camera: Camera, position: np.ndarray, rotation: np.ndarray):
    """Each solid within range that the camera may see, in the solids' order, with its pixel box (u0, u1,
    v0, v1): the boxes of solids wholly in front of the camera all at once, the others clipped at the near
    plane one by one."""
    if not len(scene.solids):
        return
    k = camera.k
    local = (scene.corners - position) @ rotation  # S×8×3 in the optical frame
    near = np.hypot(scene.corners[..., 0] - position[0], scene.corners[..., 1] - position[1]).min(axis=1)
    in_front = local[..., 2] > _NEAR
    whole = in_front.all(axis=1)
    seen = (near <= MAX_RANGE_M) & in_front.any(axis=1)
    front = local[whole]
    us = k.fx * front[..., 0] / front[..., 2] + k.cx
    vs = k.fx * front[..., 1] / front[..., 2] + k.cy
    # clipped to one past the image, so that a box off the screen stays empty and fits an integer
    boxes = np.zeros((len(scene.solids), 4), np.int64)
    boxes[whole, 0] = np.clip(np.floor(us.min(axis=1)), 0, k.width)
    boxes[whole, 1] = np.clip(np.ceil(us.max(axis=1)), -1, k.width - 1)
    boxes[whole, 2] = np.clip(np.floor(vs.min(axis=1)), 0, k.height)
    boxes[whole, 3] = np.clip(np.ceil(vs.max(axis=1)), -1, k.height - 1)
    for index in np.flatnonzero(seen).tolist():
        if whole[index]:
            u0, u1, v0, v1 = boxes[index].tolist()
            if u0 > u1 or v0 > v1:
                continue
            yield index, (u0, u1, v0, v1)
        elif (box := screen_box(camera, scene.corners[index], position, rotation)) is not None:
            yield index, box


def render(scene: Scene, camera: Camera, position: np.ndarray, rotation: np.ndarray,
           rng: np.random.Generator | None = None, noise_sigma: float = 0.0) -> Frame:
    """Render one camera at ``position`` (map, metres) with ``rotation`` (optical→map)."""
    k = camera.k
    kernels = _kernels()
    t, ground, sky_colour, tg = camera.ground_geometry(rotation[2], position[2])
    t = t.copy()

    # ground plane below the horizon (within range), sky above; d: unit rays in the map frame
    d, gx, gy, zone = kernels.rays_and_ground(
        camera.rays, rotation.astype(np.float32), tg, float(position[0]), float(position[1]),
        float(scene.zone_origin[0]), float(scene.zone_origin[1]), float(1 / scene.zone_res), scene.zone_raster)
    colour, label = kernels.ground_and_sky(zone, scene.texture(gx, gy), ground, sky_colour,
                                                  scene.zone_colour, scene.zone_contrast, scene.zone_label,
                                                  np.uint8(LABELS["sky"]))

    # solids, each only over its screen-space box
    hits: list[tuple] = []  # (solid index, pixels hit, u, v, light), in the solids' order
    for index, (u0, u1, v0, v1) in _screen_boxes(scene, camera, position, rotation):
        solid = scene.solids[index]
        idx = (np.arange(v0, v1 + 1)[:, None] * k.width + np.arange(u0, u1 + 1)[None, :]).reshape(-1)
        if isinstance(solid, Round):
            hit, hx, hy, hz, light = kernels.cylinder_hits(position, d, idx, t, float(solid.x), float(solid.y),
                                                           float(solid.radius), float(solid.height), SUN)
            found = (hit, *cylinder_surface(hx, hy, hz, solid.radius, solid.height), light)
        elif isinstance(solid, Log):
            hit, along, angle_y, angle_x, light = kernels.capsule_hits(position, d, idx, t,
                                                                       *_capsule_terms(position, solid), SUN)
            found = (hit, *capsule_surface(along, angle_y, angle_x, solid.radius), light)
        else:  # a rock: an upright prism, few in any world, in NumPy
            ts, normals, sus, svs = _intersect_prism(position, d[idx], solid)
            closer = ts < t[idx]
            hit = idx[closer]
            t[hit] = ts[closer]
            found = (hit, sus[closer], svs[closer], 0.55 + 0.45 * np.clip(_dot(normals[closer], SUN), 0.0, 1.0))
        if len(found[0]):
            hits.append((index, *found))
    if hits:
        _paint_solids(scene, colour, label, hits, kernels)

    noise = camera.pixel_noise(rng, noise_sigma) if rng is not None and noise_sigma > 0 else _NO_NOISE
    rgb, depth = kernels.finish(colour, noise, t, camera.depth_per_t)
    return Frame(rgb.reshape(k.height, k.width, 3), depth.reshape(k.height, k.width), label.reshape(k.height, k.width))
