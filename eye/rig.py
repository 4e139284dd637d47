"""What a stereo rig lets the eye do: every stereo and terrain setting derived from the calibration (focal
length, baseline, image size, mount) and the vehicle (body height, front, margin), each with an override.

The rules, at the working resolution (focal length ``f`` px, baseline ``B`` m):

- **Working resolution**: the largest of 1, 1/2, 1/3 and 1/4 of the camera's at which pixels × disparities
  stay within :data:`MATCH_BUDGET` (about 150 ms of semi-global matching on one core here, so a pair's
  whole cycle fits the 250 ms of 4 Hz), or ``--work-width``.
- **Disparity search**: covers the nearest depth that matters, ``ceil16(f·B / nearest)``. The nearest is
  where the cameras first see a point at the body's height (an obstacle the body cannot pass under), and
  never nearer than the body's front plus its margin; ``--min-range`` sets it.
- **Terrain's far limit**: where stereo's depth error ``σ_d Z² / (f B)`` (σ_d = 0.25 px) reaches
  :data:`TERRAIN_DEPTH_SIGMA_M`, to the nearest 0.1 m; ``--max-range``.
- **Ground fit band**: half the far limit (the plane is fitted to the points nearer than it); ``--ground-band``.
- **Colour learning band**: three quarters of the far limit (and only where stereo is precise, as ever);
  ``--label-range``.
- **Height window**: obstacles up to the body's height plus 0.3 m, or up to 0.1 m below the cameras if
  they are higher: above them the only matches are sky matched on noise; ``--max-height``.

On the simulator's rig (320×240, 246 px, 0.12 m, 1 m up, pitched 12°) and the LAGR body these are the
values the eye has always used: 64 disparities, 8 m, 4 m, 6 m, 0.9 m. A calibration that gives the eye
nothing to work with is refused in one line (:class:`RigError`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from lagr.vehicle.vehicle_profile import VehicleProfile

if TYPE_CHECKING:
    from eye.processor import Calibration

MATCH_BUDGET = 20e6  # working pixels × disparities a pair may cost
SCALES = (1.0, 1 / 2, 1 / 3, 1 / 4)
TERRAIN_DEPTH_SIGMA_M = 0.54  # the depth error at the terrain's far limit
DISPARITY_SIGMA_PX = 0.25  # SGBM's sub-pixel error on textured surfaces (TerrainParams.disparity_sigma_px)
MAX_DISPARITIES = 256
ABOVE_BODY_M = 0.3  # what stands this much above the body is still in the height window
BELOW_CAMERAS_M = 0.1


class RigError(ValueError):
    """A calibration or an override the eye cannot work with (one line)."""


@dataclass(frozen=True)
class RigOverrides:
    """What the command line sets by hand (None: derived)."""

    work_width: int | None = None
    min_range: float | None = None
    num_disparities: int | None = None
    max_range: float | None = None
    ground_band: float | None = None
    label_range: float | None = None
    max_height: float | None = None


@dataclass(frozen=True)
class RigSettings:
    """The eye's settings for one rig, and which of them were set by hand."""

    scale: float
    work_size: tuple[int, int]
    nearest_m: float
    num_disparities: int
    max_range_m: float
    ground_band_m: float
    label_range_m: float
    max_height_m: float
    overridden: tuple[str, ...] = field(default=())

    def describe(self) -> str:
        """One line for the log and the docs."""
        by_hand = f" (set by hand: {', '.join(self.overridden)})" if self.overridden else ""
        return (f"working at {self.work_size[0]}x{self.work_size[1]}, disparities 0-{self.num_disparities} "
                f"(nearest {self.nearest_m:.2f} m), terrain to {self.max_range_m:g} m, ground fitted within "
                f"{self.ground_band_m:g} m, colour learnt within {self.label_range_m:g} m, obstacles up to "
                f"{self.max_height_m:g} m{by_hand}")

    @property
    def nominal_ground_error_m(self) -> float:
        """How far off the mount's own ground plane may put heights at the far limit: a 1° pitch error."""
        return float(np.tan(np.radians(1.0)) * self.max_range_m)

    def status(self) -> dict[str, object]:
        return {"rig_work_width": self.work_size[0], "rig_disparities": self.num_disparities,
                "rig_nearest_m": self.nearest_m, "rig_max_range_m": self.max_range_m,
                "rig_ground_band_m": self.ground_band_m, "rig_label_range_m": self.label_range_m,
                "rig_max_height_m": self.max_height_m, "rig_overridden": ",".join(self.overridden) or "none"}


def _ceil16(value: float) -> int:
    return int(16 * math.ceil(value / 16 - 1e-9))


def check_calibration(cal: Calibration) -> None:
    """Refuse a calibration no eye can use, in one line."""
    width, height, fx, cx, cy, baseline, left_in_base = (cal.width, cal.height, cal.fx, cal.cx, cal.cy,
                                                         cal.baseline, cal.left_in_base)
    if width < 16 or height < 16:
        raise RigError(f"image size {width}x{height}: too small for stereo")
    if not (np.isfinite([fx, cx, cy, baseline]).all() and fx > 0):
        raise RigError(f"focal length {fx!r} px: must be a positive number")
    if not baseline > 0:
        raise RigError(f"baseline {baseline!r} m: must be positive (the right camera to the left one's right); "
                       "a zero or negative one is a wrong sign or a swapped pair")
    if not (0 <= cx < width and 0 <= cy < height):
        raise RigError(f"principal point ({cx:g}, {cy:g}) lies outside the {width}x{height} image: the image "
                       "size is not the camera's")
    if not np.isfinite(left_in_base).all() or left_in_base[2, 3] <= 0:
        raise RigError(f"the cameras are {left_in_base[2, 3]:.2f} m above the ground: the mount puts them at or "
                       "under it (left_in_base's z is the height above the ground)")


def _downward(cal: Calibration) -> float:
    """The steepest downward slope of the image's rays in base_link per unit of depth (optical z), over the
    image's border (negative: downward)."""
    us = np.linspace(0, cal.width - 1, 9)
    vs = np.linspace(0, cal.height - 1, 9)
    border = np.array([(u, cal.height - 1) for u in us] + [(u, 0) for u in us] + [(0, v) for v in vs]
                      + [(cal.width - 1, v) for v in vs], float)
    rays = np.c_[(border[:, 0] - cal.cx) / cal.fx, (border[:, 1] - cal.cy) / cal.fx, np.ones(len(border))]
    return float((rays @ cal.left_in_base[:3, :3].T)[:, 2].min())


def derive(cal: Calibration, vehicle: VehicleProfile, overrides: RigOverrides | None = None) -> RigSettings:
    """The eye's settings for ``cal``'s rig and ``vehicle``'s body (see the module's docstring for the rules)."""
    o = overrides or RigOverrides()
    check_calibration(cal)
    width, height, fx, baseline, left_in_base = cal.width, cal.height, cal.fx, cal.baseline, cal.left_in_base
    by_hand = tuple(name for name in RigOverrides.__dataclass_fields__ if getattr(o, name) is not None)
    camera_height, camera_ahead = float(left_in_base[2, 3]), float(left_in_base[0, 3])
    reach = max(0.1, vehicle.front_m + vehicle.safety_margin_m - camera_ahead)
    if o.min_range is not None:
        nearest = o.min_range
    else:
        slope = _downward(cal)
        drop = camera_height - vehicle.height_m
        body_seen = drop / -slope if slope < 0 and drop > 0 else reach  # depth at which the body's height shows
        nearest = max(reach, body_seen)
    if not nearest > 0:
        raise RigError(f"--min-range {nearest:g} m: must be positive")

    def disparities(scale: float) -> int:
        if o.num_disparities is not None:
            return o.num_disparities
        return min(MAX_DISPARITIES, max(16, _ceil16(fx * scale * baseline / nearest)))

    if o.work_width is not None:
        if not 16 <= o.work_width <= width:
            raise RigError(f"--work-width {o.work_width}: must be within 16..{width} (the camera's width)")
        scale = o.work_width / width
    else:
        scale = next((s for s in SCALES if (width * s) * (height * s) * disparities(s) <= MATCH_BUDGET), SCALES[-1])
    work = (int(round(width * scale)), int(round(height * scale)))
    f_work = fx * scale
    far = o.max_range if o.max_range is not None else \
        round(math.sqrt(TERRAIN_DEPTH_SIGMA_M * f_work * baseline / DISPARITY_SIGMA_PX), 1)
    num = disparities(scale)
    measurable = f_work * baseline / num  # the nearest depth the search reaches
    if far <= max(nearest, measurable):
        raise RigError(f"the rig's range is empty: its terrain reaches {far:g} m, but nothing nearer than "
                       f"{max(nearest, measurable):.2f} m is measured (baseline {baseline:g} m, focal length "
                       f"{f_work:.0f} px at {work[0]} px wide); a wider baseline, a longer lens or --max-range")
    ground = o.ground_band if o.ground_band is not None else round(far / 2, 2)
    label = o.label_range if o.label_range is not None else round(0.75 * far, 2)
    ceiling = o.max_height if o.max_height is not None else \
        round(max(vehicle.height_m + ABOVE_BODY_M, camera_height - BELOW_CAMERAS_M), 2)
    return RigSettings(scale, work, round(nearest, 3), num, far, ground, label, ceiling, by_hand)
