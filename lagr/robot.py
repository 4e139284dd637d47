"""The LAGR robot's geometry and limits (paper §III-A, Fig. 2), in one place.

``base_link`` sits at the turning axis, just behind the front axle: the body
reaches ``FRONT`` metres ahead of it and ``REAR`` metres behind it. The
planner's *optimistic* footprint is a circle with the drive-wheel width as
diameter; the controllers' *pessimistic* footprint is the real rectangle plus
a safety margin, rotated about the turning axis; the *circumscribed* circle
(what a pessimistic planner would inflate by) is the sweep of turning in place.
"""

from __future__ import annotations

import math

import numpy as np

LENGTH_M = 0.90
WIDTH_M = 0.60
HEIGHT_M = 0.60
MASS_KG = 90.0
FRONT_M = 0.15  # body ahead of the turning axis
REAR_M = LENGTH_M - FRONT_M  # body behind the turning axis
TOP_SPEED_MPS = 1.3
WHEEL_SEPARATION_M = 0.52  # drive wheel centres
WHEEL_RADIUS_M = 0.19
MAX_YAW_RATE_RPS = 2.0 * TOP_SPEED_MPS / WHEEL_SEPARATION_M
DEFAULT_SAFETY_MARGIN_M = 0.15  # controllers veto what this grown body would hit

OPTIMISTIC_RADIUS_M = WIDTH_M / 2.0
CIRCUMSCRIBED_RADIUS_M = math.hypot(REAR_M, WIDTH_M / 2.0)  # ≈ 0.81 m


def body_corners(margin: float = 0.0) -> np.ndarray:
    """The body rectangle in base_link, grown by ``margin``: 4×2, CCW from front-left."""
    front, rear, half = FRONT_M + margin, REAR_M + margin, WIDTH_M / 2.0 + margin
    return np.array([[front, half], [-rear, half], [-rear, -half], [front, -half]])


def footprint_in_map(x: float, y: float, yaw: float, margin: float = 0.0) -> np.ndarray:
    """Body corners in the map frame for a robot at (x, y, yaw)."""
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    return body_corners(margin) @ rot.T + np.array([x, y])


def wheel_speeds(v: float, omega: float) -> tuple[float, float]:
    """Left and right drive wheel ground speeds for body twist (v, ω)."""
    half = WHEEL_SEPARATION_M / 2.0
    return v - omega * half, v + omega * half


