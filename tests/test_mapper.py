"""The planner's stereo cells weigh obstacle looks against ground looks: a stray
look does not move a settled cell, a persistent one does, and the weighing
survives a save and a restart. The controllers' cells keep the newest look."""

from __future__ import annotations

import numpy as np

from planner_host.gridmap import GridSpec
from planner_host.mapper import LETHAL, T_FAR, T_GROUND, T_OBSTACLE, Mapper, MapperParams

GROUND, OBSTACLE, FAR = 0, 1, 2  # TerrainPatch kinds


def _mapper(**params) -> Mapper:
    params = {"evidence_limit": 3, **params}  # weighing (the default is the paper's newest-wins)
    return Mapper(GridSpec(resolution=0.1, size_m=10.0, origin_x=-5.0, origin_y=-5.0), MapperParams(**params))


def _look(mapper: Mapper, kind: int, x: float = 1.0, y: float = 1.0, pixels: int = 1):
    return mapper.add_terrain(np.full(pixels, x), np.full(pixels, y), np.full(pixels, kind),
                              np.full(pixels, 0.4), np.ones(pixels))


def _kind(mapper: Mapper, x: float = 1.0, y: float = 1.0) -> int:
    """The planner's (settled) kind of a cell."""
    ix, iy = mapper.grid.index(x, y)
    return int(mapper.settled[iy, ix])


def test_one_obstacle_look_is_an_unconfirmed_obstacle_and_a_second_makes_it_lethal():
    mapper = _mapper()
    ix, iy = _look(mapper, OBSTACLE)
    assert _kind(mapper) == T_FAR, "unconfirmed: the controllers keep clear, the planner finds it dear"
    assert 0 < mapper.cost[iy[0], ix[0]] < LETHAL
    _look(mapper, OBSTACLE)
    assert _kind(mapper) == T_OBSTACLE
    assert mapper.cost[iy[0], ix[0]] == LETHAL


def test_a_stray_obstacle_look_does_not_close_a_cell_seen_as_ground_and_a_persistent_one_does():
    mapper = _mapper()
    for _ in range(5):
        _look(mapper, GROUND)
    _look(mapper, OBSTACLE)
    assert _kind(mapper) == T_GROUND, "one stray look against three (saturated) ground looks"
    _look(mapper, OBSTACLE)
    assert _kind(mapper) == T_GROUND, "two against three"
    _look(mapper, OBSTACLE)
    assert _kind(mapper) == T_GROUND, "three against three: a tie changes nothing"
    _look(mapper, OBSTACLE)
    assert _kind(mapper) == T_FAR, "four against three: outnumbered, but not yet confirmed"
    _look(mapper, OBSTACLE)
    assert _kind(mapper) == T_OBSTACLE


def test_one_ground_look_then_one_obstacle_look_stays_ground_and_the_other_way_round_stays_obstacle():
    mapper = _mapper()
    _look(mapper, GROUND)
    _look(mapper, OBSTACLE)
    assert _kind(mapper) == T_GROUND, "a stray look at a cell seen once as ground does not close it"
    for _ in range(2):
        _look(mapper, OBSTACLE, x=2.0)
    _look(mapper, GROUND, x=2.0)
    assert _kind(mapper, x=2.0) == T_OBSTACLE, "a confirmed obstacle stays one until outnumbered"
    _look(mapper, GROUND, x=2.0)
    assert _kind(mapper, x=2.0) == T_OBSTACLE, "a tie changes nothing"
    _look(mapper, GROUND, x=2.0)
    assert _kind(mapper, x=2.0) == T_GROUND


def test_a_tie_within_the_first_patch_still_marks_the_cell_seen():
    mapper = _mapper()
    mapper.add_terrain(np.array([1.0, 1.0]), np.array([1.0, 1.0]), np.array([GROUND, OBSTACLE]),
                       np.full(2, 0.4), np.ones(2))
    assert _kind(mapper) == T_FAR, "no kind before: the newest look, an unconfirmed obstacle"


def test_evidence_saturates_so_an_old_obstacle_can_still_be_cleared():
    mapper = _mapper()
    for _ in range(20):
        _look(mapper, OBSTACLE)
    for _ in range(4):
        _look(mapper, GROUND)
    assert _kind(mapper) == T_GROUND, "four ground looks outnumber the three (saturated) obstacle looks"
    assert mapper.cost[mapper.grid.index(1.0, 1.0)[::-1]] < LETHAL


def test_many_pixels_in_one_patch_count_as_many_looks():
    mapper = _mapper()
    _look(mapper, GROUND, pixels=3)
    _look(mapper, OBSTACLE, pixels=2)
    assert _kind(mapper) == T_GROUND


def test_limit_zero_is_the_papers_newest_wins():
    mapper = _mapper(evidence_limit=0)
    for _ in range(5):
        _look(mapper, GROUND)
    _look(mapper, OBSTACLE)
    assert _kind(mapper) == T_OBSTACLE
    _look(mapper, GROUND)
    assert _kind(mapper) == T_GROUND
    assert mapper.settled is mapper.terrain, "newest-wins: the planner plans on the terrain layer itself"


def test_a_far_look_does_not_overrule_a_near_obstacle_but_marks_ground_far():
    mapper = _mapper()
    _look(mapper, OBSTACLE, pixels=2)
    _look(mapper, FAR)
    assert _kind(mapper) == T_OBSTACLE
    _look(mapper, GROUND, x=2.0)
    _look(mapper, FAR, x=2.0)
    assert _kind(mapper, x=2.0) == T_FAR


def test_the_evidence_survives_save_and_load_and_an_old_map_gets_one_look_per_cell(tmp_path):
    mapper = _mapper()
    for _ in range(5):
        _look(mapper, GROUND)
    mapper.save(tmp_path / "map.npz")
    restored = _mapper()
    assert restored.load(tmp_path / "map.npz")
    _look(restored, OBSTACLE)
    assert _kind(restored) == T_GROUND, "the restored cell still has its three ground looks"

    data = dict(np.load(tmp_path / "map.npz"))
    del data["evidence"], data["settled"]  # as saved before the planner had its own stereo layer
    np.savez_compressed(tmp_path / "old.npz", **data)
    old = _mapper()
    assert old.load(tmp_path / "old.npz")
    _look(old, OBSTACLE)
    assert _kind(old) == T_GROUND, "a map without evidence: its ground cell was one look, a tie changes nothing"


def test_the_controllers_cells_take_the_newest_look_at_once():
    """Safety does not wait for evidence: a log end seen as ground from afar is an
    obstacle to the controllers on the first look that sees it standing up."""
    mapper = _mapper()
    for _ in range(5):
        _look(mapper, GROUND)
    _look(mapper, OBSTACLE)
    ix, iy = mapper.grid.index(1.0, 1.0)
    assert mapper.terrain[iy, ix] == T_OBSTACLE
    assert _kind(mapper) == T_GROUND, "while the planner still weighs it"


def test_each_cell_remembers_when_it_was_last_seen_across_a_restart(tmp_path):
    mapper = _mapper(evidence_limit=0)
    mapper.add_terrain(np.array([1.0]), np.array([1.0]), np.array([OBSTACLE]), np.array([0.4]), np.ones(1), 12.5)
    mapper.add_colour(np.array([2.0]), np.array([2.0]), np.array([0.9]), np.ones(1), 13.0)
    mapper.add_terrain(np.array([1.0]), np.array([1.0]), np.array([FAR]), np.array([0.4]), np.ones(1), 20.0)
    t = mapper.grid.index(1.0, 1.0)
    c = mapper.grid.index(2.0, 2.0)
    assert mapper.terrain_seen[t[1], t[0]] == 12.5, "a far look does not place a near obstacle again"
    assert mapper.colour_seen[c[1], c[0]] == 13.0
    assert np.isneginf(mapper.terrain_seen[c[1], c[0]]), "never seen: as if long ago"
    mapper.save(tmp_path / "map.npz")
    restored = _mapper(evidence_limit=0)
    assert restored.load(tmp_path / "map.npz")
    assert restored.terrain_seen[t[1], t[0]] == 12.5


def test_a_new_layer_is_one_class_and_one_line_and_is_saved_and_restored_with_the_map(tmp_path):
    from planner_host.map_layers import MarkLayer

    class Mud(MarkLayer):
        name = "mud"

    def with_mud() -> tuple[Mapper, Mud]:
        mapper = _mapper(evidence_limit=0)
        mud = Mud(mapper.grid, mapper.params)
        mapper.layers.append(mud)
        return mapper, mud

    mapper, mud = with_mud()
    _look(mapper, GROUND, 2.0, 2.0)
    ix, iy = mapper.grid.index(2.0, 2.0)
    assert mapper.cost[iy, ix] < LETHAL
    changed = mapper._recompute(*mud.mark(2.0, 2.0, 0.15))
    assert mapper.cost[iy, ix] == LETHAL and len(changed[0]) > 0
    mapper.save(tmp_path / "map.npz")
    restored, restored_mud = with_mud()
    assert restored.load(tmp_path / "map.npz")
    assert restored_mud.marks[iy, ix] and restored.mud[iy, ix], "the layer's grid came back, by its name too"
    assert (restored.cost == mapper.cost).all()


def test_the_layers_combine_as_the_planner_expects():
    mapper = _mapper(evidence_limit=0)
    one = np.ones(1)
    cell = mapper.grid.index(1.0, 1.0)[::-1]
    mapper.add_colour(one, one, np.array([0.5]), one)
    colour_only = int(mapper.cost[cell])
    assert colour_only == 127 * 200 // 254, "colour alone: a soft cost"
    _look(mapper, GROUND)
    assert mapper.cost[cell] == colour_only // 2, "stereo ground tempers colour"
    _look(mapper, FAR)
    assert mapper.cost[cell] == 120, "a far obstacle is dear, not lethal"
    mapper.add_hazard(-2.0, -2.0)
    assert mapper.cost[mapper.grid.index(-2.0, -2.0)[::-1]] == LETHAL, "a hazard alone is lethal and known"
    assert mapper.cost[mapper.grid.index(3.0, 3.0)[::-1]] == 255, "nothing seen: unknown"
