"""The LAGR robot's geometry, as the paper gives it and docs/architecture.md declares it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lagr import robot


def test_body_about_the_turning_axis():
    corners = robot.body_corners()
    assert corners[:, 0].max() == pytest.approx(0.15)
    assert corners[:, 0].min() == pytest.approx(-0.75)
    assert corners[:, 1].max() - corners[:, 1].min() == pytest.approx(0.60)


def test_footprints():
    assert robot.OPTIMISTIC_RADIUS_M == pytest.approx(0.30)
    assert robot.CIRCUMSCRIBED_RADIUS_M == pytest.approx(0.81, abs=0.01)
    grown = robot.body_corners(robot.DEFAULT_SAFETY_MARGIN_M)
    assert grown[:, 0].max() == pytest.approx(0.15 + robot.DEFAULT_SAFETY_MARGIN_M)
    assert grown[:, 1].max() - grown[:, 1].min() == pytest.approx(0.60 + 2 * robot.DEFAULT_SAFETY_MARGIN_M)
    assert robot.TOP_SPEED_MPS == pytest.approx(1.3)


def test_footprint_in_map_rotates_about_base_link():
    pts = robot.footprint_in_map(1.0, 2.0, math.pi / 2)
    # facing +y: the tail is 0.75 m below base_link
    assert pts[:, 1].min() == pytest.approx(2.0 - 0.75)
    assert np.allclose(pts.mean(axis=0), [1.0, 2.0 - 0.30])


def test_wheel_speeds_of_a_twist():
    left, right = robot.wheel_speeds(0.8, 0.5)
    assert ((left + right) / 2, (right - left) / robot.WHEEL_SEPARATION_M) == pytest.approx((0.8, 0.5))
