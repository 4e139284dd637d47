"""World files: shipped worlds load and have the geometry their experiments
need; bad files give one clear message naming the file and the field."""

from __future__ import annotations

import math

import pytest

from lagr.vehicle.vehicle_profile import load_vehicle
from sim_bridge.world import WorldError, load_world, obstacle_distance, parse_world, shipped_worlds

LAGR = load_vehicle("lagr")

GOOD = """
name: t
gps_origin: {lat: 33.7756, lon: -84.3963}
bounds: {xmin: -10, ymin: -10, xmax: 30, ymax: 10}
start: {x: 0.0, y: 0.0, yaw: 0.0}
goal: {x: 20.0, y: 0.0}
obstacles:
  - {kind: tree, x: 4.0, y: 1.5, radius: 0.25, height: 4.0}
  - {kind: log, from: [6.0, -3.0], to: [6.0, -0.6], radius: 0.2}
  - {kind: rock, polygon: [[9, -1], [10, -1.2], [10.2, -0.2]], height: 0.5}
  - {kind: bush, x: 12.0, y: 2.0, radius: 0.6, height: 0.9}
zones:
  - {kind: mud, polygon: [[14, -2], [17, -2], [17, 1], [14, 1]]}
"""


def test_design_example_parses():
    world = parse_world(GOOD, "example.yaml")
    assert [o.kind for o in world.obstacles] == ["tree", "log", "rock", "bush"]
    assert world.zone_at(15, 0) == "mud"
    assert world.zone_at(0, 0) == "grass"
    assert world.goal == (20.0, 0.0)


def test_all_required_worlds_are_shipped():
    assert {"cul_de_sac", "open_field", "forest", "narrow_passage", "mud_field"} <= set(shipped_worlds())


@pytest.mark.parametrize("name", shipped_worlds())
def test_shipped_worlds_load(name):
    world = load_world(name)
    assert world.name == name
    assert world.bounds.contains(*world.goal)


def test_world_by_path(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text(GOOD)
    assert load_world(str(path)).name == "t"


def _gap(world, x, y0, y1, step=0.005):
    """Free length along the vertical line x between y0 and y1."""
    free = [y0 + i * step for i in range(int((y1 - y0) / step)) if world.distance_to_obstacles(x, y0 + i * step) > 0]
    return (max(free) - min(free)) if free else 0.0


def _hgap(world, y, x0, x1, step=0.005):
    free = [x0 + i * step for i in range(int((x1 - x0) / step)) if world.distance_to_obstacles(x0 + i * step, y) > 0]
    return (max(free) - min(free)) if free else 0.0


def test_cul_de_sac_opening_fits_the_circle_but_not_the_body():
    world = load_world("cul_de_sac")
    opening = _gap(world, 6.0, -1.0, 1.0)
    optimistic = 2 * LAGR.optimistic_radius_m
    pessimistic = LAGR.width_m + 2 * LAGR.safety_margin_m
    assert opening >= optimistic + 0.15, "the planner's circle must pass with clear slack at 0.1 m cells"
    assert opening < pessimistic, "the veto controllers' footprint must not fit"
    # Right behind the opening the way on is blocked straight ahead ...
    assert world.distance_to_obstacles(7.6, 0.0) < 0
    # ... and turns at once into passages the map can keep open (1.2 m: 0.6 m of slack for the
    # planner's circle, six cells) but in which the body cannot turn round (1.62 m needed).
    corridor = _hgap(world, 0.5, 6.0, 7.6)  # between the east wall and the blocking log
    assert corridor == pytest.approx(1.2, abs=0.02)
    assert corridor < 2 * LAGR.circumscribed_radius_m
    assert _gap(world, 7.6, 1.0, 2.6) == pytest.approx(1.2, abs=0.05)  # past the log's end, under the cap
    # The open side (west) is wide open.
    assert _gap(world, -3.5, -5, 5) > 9.5


def test_narrow_passage_admits_the_body_but_not_the_circumscribed_circle():
    world = load_world("narrow_passage")
    gap = _gap(world, 8.0, -2.0, 2.0)
    assert LAGR.width_m + 2 * LAGR.safety_margin_m < gap < 2 * LAGR.circumscribed_radius_m


def test_mud_field_has_two_distant_mud_patches():
    world = load_world("mud_field")
    mud = [z for z in world.zones if z.kind == "mud"]
    assert len(mud) == 2
    c = [(sum(p[0] for p in z.polygon) / 4, sum(p[1] for p in z.polygon) / 4) for z in mud]
    assert math.dist(*c) > 10


BAD_CASES = [
    ("name: [unclosed", "YAML syntax error at line 1"),
    (GOOD.replace("kind: tree", "kind: boulder"), "obstacles[0].kind: unknown kind 'boulder'"),
    (GOOD.replace("radius: 0.25, ", ""), "obstacles[0].radius: missing"),
    (GOOD.replace("radius: 0.25", "radius: big"), "obstacles[0].radius: must be a number, got 'big'"),
    (GOOD.replace("radius: 0.25", "radius: -1"), "obstacles[0].radius: must be positive"),
    (GOOD.replace("start: {x: 0.0, y: 0.0", "start: {x: 4.0, y: 1.5"),
     "start: the robot at (4.0, 1.5) would be inside"),
    (GOOD.replace("goal: {x: 20.0", "goal: {x: 99.0"), "goal: (99.0, 0.0) is outside the bounds"),
    (GOOD.replace("from: [6.0, -3.0], ", ""), "obstacles[1].from: missing"),
    (GOOD.replace("[[9, -1], [10, -1.2], [10.2, -0.2]]", "[[9, -1]]"), "obstacles[2].polygon: must be a list of at"),
    (GOOD.replace("kind: mud", "kind: lava"), "zones[0].kind: unknown zone kind 'lava'"),
    (GOOD.replace("bounds:", "bownds:"), "bownds: unknown field"),
    (GOOD.replace("height: 4.0}", "height: 4.0, colour: red}"), "obstacles[0]: unknown field(s) colour"),
    (GOOD.replace("gps_origin: {lat: 33.7756, lon: -84.3963}\n", ""), "gps_origin: missing"),
    ("", "(top level): the file is empty"),
    ("- 1\n- 2\n", "(top level): must be a mapping"),
]


@pytest.mark.parametrize("text, message", BAD_CASES)
def test_bad_world_files_name_file_and_field(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(WorldError) as info:
        load_world(str(path))
    assert str(info.value).startswith(f"{path}: ")
    assert message in str(info.value)


def test_unknown_world_name_lists_shipped_ones():
    with pytest.raises(WorldError, match="shipped worlds: .*cul_de_sac"):
        load_world("atlantis")


def test_obstacle_distance_signs():
    world = parse_world(GOOD)
    tree, log, rock, bush = world.obstacles
    assert obstacle_distance(tree, 4.0, 1.5) < 0 < obstacle_distance(tree, 4.0, 2.0)
    assert obstacle_distance(log, 6.0, -2.0) == pytest.approx(-0.2)
    assert obstacle_distance(rock, 9.8, -0.9) < 0 < obstacle_distance(rock, 9.0, 0.0)
    assert obstacle_distance(bush, 12.0, 2.7) == pytest.approx(0.1)
