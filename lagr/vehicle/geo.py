"""GPS geodesy for a local site: WGS-84 lat/lon <-> the ``map`` ENU plane.

A local tangent plane at a datum (lat0, lon0) with the WGS-84 radii of
curvature there; accurate to centimetres over the few hundred metres a LAGR
course spans.
"""

from __future__ import annotations

import math

A = 6378137.0  # WGS-84 semi-major axis
E2 = 6.69437999014e-3  # first eccentricity squared


def _radii(lat0_deg: float) -> tuple[float, float]:
    phi = math.radians(lat0_deg)
    s = math.sin(phi)
    denom = math.sqrt(1 - E2 * s * s)
    meridian = A * (1 - E2) / denom ** 3
    normal = A / denom
    return meridian, normal * math.cos(phi)


def enu_to_latlon(x: float, y: float, lat0: float, lon0: float) -> tuple[float, float]:
    north_radius, east_radius = _radii(lat0)
    return lat0 + math.degrees(y / north_radius), lon0 + math.degrees(x / east_radius)


def latlon_to_enu(lat: float, lon: float, lat0: float, lon0: float) -> tuple[float, float]:
    north_radius, east_radius = _radii(lat0)
    return math.radians(lon - lon0) * east_radius, math.radians(lat - lat0) * north_radius
