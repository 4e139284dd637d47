"""The rig decides (``eye.rig``): every stereo and terrain setting follows from the calibration and the body.
The simulator's rig keeps the values the paper's runs were made with; a car rig (1242x375, 0.54 m, 1.65 m up,
level: a public driving dataset's geometry) gets its own; calibrations no eye can use are refused in one line;
and on pairs rendered through that car rig the eye sees obstacles 6-17 m ahead that the simulator's settings
leave out."""

from __future__ import annotations

import pytest

from experiments.eye_figure import rendered_pair, rig_calibration
from eye.processor import Calibration, EyeProcessor
from eye.rig import RigError, RigOverrides, derive
from eye.terrain import FAR_OBSTACLE, OBSTACLE
from lagr.vehicle.vehicle_profile import load_vehicle
from sim_bridge.cameras import CAR_RIG, CameraRig, RigParams
from sim_bridge.render import _solid_box

LAGR = load_vehicle("lagr")


def _calibration(params: RigParams) -> Calibration:
    return rig_calibration(CameraRig(params))


def _derive(cal: Calibration, overrides: RigOverrides | None = None):
    return derive(cal, LAGR, overrides)


def test_the_simulator_s_rig_keeps_the_settings_its_runs_were_made_with():
    rig = _derive(_calibration(RigParams()))
    assert (rig.scale, rig.work_size, rig.num_disparities) == (1.0, (320, 240), 64)
    assert (rig.max_range_m, rig.ground_band_m, rig.label_range_m, rig.max_height_m) == (8.0, 4.0, 6.0, 0.9)
    assert rig.overridden == ()


def test_a_car_rig_gets_a_working_resolution_and_ranges_of_its_own():
    rig = _derive(_calibration(CAR_RIG))
    assert rig.work_size == (621, 188) and rig.num_disparities == 64, "half size: the 4 Hz budget"
    assert 3.5 < rig.nearest_m < 4.5, "where a level camera 1.65 m up first sees the body's 0.6 m"
    assert rig.max_range_m == 20.5 and rig.ground_band_m == 10.25 and rig.label_range_m == 15.38
    assert rig.max_height_m == 1.55, "up to 0.1 m below the cameras, not the simulator's 0.9 m"


def test_every_setting_can_be_set_by_hand():
    overrides = RigOverrides(work_width=1242, min_range=8.0, max_range=30.0, ground_band=12.0, label_range=9.0,
                             max_height=2.5)
    rig = _derive(_calibration(CAR_RIG), overrides)
    assert rig.work_size == (1242, 375) and rig.num_disparities == 64  # 721 px x 0.54 m / 8 m = 48.7
    assert (rig.max_range_m, rig.ground_band_m, rig.label_range_m, rig.max_height_m) == (30.0, 12.0, 9.0, 2.5)
    assert set(rig.overridden) == {"work_width", "min_range", "max_range", "ground_band", "label_range",
                                   "max_height"}
    assert _derive(_calibration(CAR_RIG), RigOverrides(num_disparities=128)).num_disparities == 128


@pytest.mark.parametrize(("change", "message"), [
    (lambda c: setattr(c, "baseline", 0.0), "baseline 0.0 m: must be positive"),
    (lambda c: setattr(c, "baseline", -0.54), "a wrong sign or a swapped pair"),
    (lambda c: setattr(c, "cx", 2000.0), "the image size is not the camera's"),
    (lambda c: c.left_in_base.__setitem__((2, 3), -0.2), "at or under it"),
    (lambda c: setattr(c, "baseline", 0.002), "the rig's range is empty"),
])
def test_a_calibration_no_eye_can_use_is_refused_in_one_line(change, message):
    cal = _calibration(CAR_RIG)
    change(cal)
    with pytest.raises(RigError, match=message) as refused:
        _derive(cal)
    assert "\n" not in str(refused.value)


def _found(processor: EyeProcessor, obstacles, cal: Calibration, left, right) -> list[bool]:
    """For each obstacle, whether the eye marks a standing cell within two cells of its footprint's box."""
    t = processor.process(left, right, cal, (0.0, 0.0, 0.0)).terrain
    standing = (t.kind == OBSTACLE) | (t.kind == FAR_OBSTACLE)
    found = []
    for solid in obstacles:
        box, _ = _solid_box(solid)
        (x0, y0), (x1, y1) = box.min(axis=0) - 0.2, box.max(axis=0) + 0.2
        found.append(bool(((t.x >= x0) & (t.x <= x1) & (t.y >= y0) & (t.y <= y1) & standing).any()))
    return found


def test_on_a_car_rig_the_eye_sees_obstacles_the_simulator_s_settings_left_out():
    left, right, cal, obstacles = rendered_pair()  # rocks 0.4-1.5 m high 6-15 m ahead, a tree at 17 m
    assert len(obstacles) == 5
    derived = _found(EyeProcessor(vehicle=LAGR), obstacles, cal, left, right)
    assert derived == [True] * 5, derived
    # the simulator's settings on the same pair (its disparities, 8 m, 0.9 m): all but the nearest rock missing
    fixed = RigOverrides(work_width=1242, num_disparities=64, max_range=8.0, ground_band=4.0, label_range=6.0,
                         max_height=0.9)
    assert _found(EyeProcessor(vehicle=LAGR, overrides=fixed), obstacles, cal, left, right)[1:] == [False] * 4
