"""Vehicle profiles: the shipped ones load with the bodies they declare, and a bad file is refused in one line."""

import math
from pathlib import Path

import pytest

from lagr.vehicle.vehicle_profile import VehicleError, load_vehicle, parse_vehicle, shipped_vehicles

SHIPPED = Path(__file__).resolve().parents[1] / "lagr" / "vehicle" / "vehicles"
GOOD = (SHIPPED / "lagr.yaml").read_text()


def test_the_shipped_profiles_are_the_paper_s_robot_and_two_agilex_bases():
    assert {"lagr", "agilex_scout2", "agilex_scout_mini"} <= set(shipped_vehicles())
    lagr = load_vehicle("lagr")
    assert (lagr.length_m, lagr.width_m, lagr.front_m, lagr.rear_m) == (0.90, 0.60, 0.15, 0.75)
    assert lagr.optimistic_radius_m == 0.30 and lagr.circumscribed_radius_m == pytest.approx(0.8078, abs=1e-4)
    assert lagr.protocol == "lagr" and lagr.has("bumper") and lagr.has("gps")
    for name in ("agilex_scout2", "agilex_scout_mini"):
        base = load_vehicle(name)
        assert base.protocol == "agilex_v2" and base.bitrate == 500_000
        assert base.front_m == pytest.approx(base.rear_m), "skid-steer: it turns about the body centre"
        assert not base.has("gps") and base.has("wheel_odometry") and base.has("rc")
        assert base.circumscribed_radius_m == pytest.approx(math.hypot(base.length_m, base.width_m) / 2)


def test_a_profile_is_found_by_path_as_well_as_by_name(tmp_path, monkeypatch):
    (tmp_path / "lagr.dbc").write_text((SHIPPED / "lagr.dbc").read_text())
    mine = tmp_path / "mine.yaml"
    mine.write_text(GOOD.replace("name: lagr", "name: mine"))
    monkeypatch.chdir(tmp_path.parent)  # a directory named like a profile does not shadow it
    assert load_vehicle(str(mine)).name == "mine"
    assert load_vehicle("lagr").source.endswith("lagr/vehicle/vehicles/lagr.yaml")


def test_the_body_geometry_follows_the_turning_axis():
    lagr = load_vehicle("lagr")
    corners = lagr.body_corners()
    assert corners.tolist() == [[0.15, 0.30], [-0.75, 0.30], [-0.75, -0.30], [0.15, -0.30]]
    turned = lagr.footprint_in_map(1.0, 2.0, math.pi / 2)
    assert turned[0] == pytest.approx([1.0 - 0.30, 2.0 + 0.15]), "front-left corner, robot facing +y"
    assert lagr.wheel_speeds(1.0, 0.0) == (1.0, 1.0)
    assert lagr.twist(*lagr.wheel_speeds(0.4, 0.7)) == pytest.approx((0.4, 0.7))


@pytest.mark.parametrize("change, message", [
    (("length_m: 0.90", "length_m: -0.9"), "body.length_m: must be positive, got -0.9"),
    (("  width_m: 0.60\n", ""), "body.width_m: missing"),
    (("track_m: 0.52", "track_m: 0.70"), "wheels.track_m: must be at most 0.6, got 0.7"),
    (("axis_from_front_m: 0.15", "axis_from_front_m: 1.2"), "body.axis_from_front_m: must be from 0 to 0.9"),
    (("top_speed_mps: 1.3", "top_speed_mps: .nan"), "limits.top_speed_mps: must be a number"),
    (("protocol: lagr", "protocol: canopen"), "can.protocol: unknown 'canopen' (expected one of lagr, agilex_v2)"),
    (("dbc: lagr.dbc", "dbc: nowhere.dbc"), "can.dbc: no such file"),
    (("bitrate: 500000", "bitrate: 500000.5"), "can.bitrate: must be a whole number"),
    (("sensors: [wheel_odometry", "sensors: [lidar, wheel_odometry"), "sensors: unknown 'lidar'"),
    (("safety_margin_m: 0.15", "safety_margin_m: 0.15\nwheel_base: 1"), "unknown field(s) wheel_base"),
    (("wheels:\n  track_m: 0.52             # drive wheel centres\n  radius_m: 0.19", "wheels: 0.5"),
     "wheels: must be a mapping"),
    (("name: lagr", "name: [lagr"), "YAML syntax error at line"),
])
def test_a_bad_profile_is_refused_naming_the_file_and_the_field(change, message):
    with pytest.raises(VehicleError) as refused:
        parse_vehicle(GOOD.replace(*change), "my.yaml", SHIPPED)
    text = str(refused.value)
    assert text.startswith("my.yaml: ") and message in text and "\n" not in text


def test_an_unknown_vehicle_name_lists_the_shipped_ones():
    with pytest.raises(VehicleError, match="no vehicle named 'tank'; shipped vehicles: agilex_scout2"):
        load_vehicle("tank")


HIGH_RIG = (SHIPPED / "lagr_high_rig.yaml").read_text()


def test_a_profile_may_bring_its_own_stereo_rig_and_the_others_have_the_simulator_s():
    from deploy.topology import MissionOptions, host_specs
    from sim_bridge.world import load_world, resolve_world_path

    assert load_vehicle("lagr").cameras.image_size == "320x240"
    high = load_vehicle("lagr_high_rig")
    assert (high.cameras.width, high.cameras.baseline_m, high.cameras.mount_z_m) == (480, 0.30, 1.5)
    world = load_world("cul_de_sac")
    specs = {s.name: s.argv for s in host_specs(MissionOptions(resolve_world_path("cul_de_sac"), world, vehicle=high))}
    for eye in ("eye/left", "eye/right"):
        argv = specs[eye]
        assert argv[argv.index("--image-size") + 1] == "480x320" and "lagr_high_rig" in argv


@pytest.mark.parametrize("change, message", [
    (("  width: 480", "  width: 480.5"), "cameras.width: must be a whole number of pixels"),
    (("  baseline_m: 0.30", "  baseline_m: 0"), "cameras.baseline_m: must be positive"),
    (("  mount_z_m: 1.5", "  mount_z_m: -1.5"), "cameras.mount_z_m: must be positive"),
    (("  pitch_deg: 15.0", "  pitch_deg: 15.0\n  roll_deg: 2"), "unknown field(s) roll_deg"),
])
def test_a_bad_camera_rig_in_a_profile_is_refused_in_one_line(change, message):
    with pytest.raises(VehicleError) as refused:
        parse_vehicle(HIGH_RIG.replace(*change), "my.yaml", SHIPPED)
    assert message in str(refused.value) and "\n" not in str(refused.value)
