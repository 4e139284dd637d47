"""Controllers, vetoes and the arbiter; the feedback closes a too-narrow gap."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lagr.vehicle.vehicle_profile import load_vehicle
from planner_host.arbiter import Arbiter, Feedback
from planner_host.controllers import ACTIONS, Context, Veto
from planner_host.gridmap import GridSpec
from planner_host.mapper import Mapper
from planner_host.modes import MODES, mode
from planner_host.planner import GridPlanner

LAGR = load_vehicle("lagr")


def ctx(stereo=(), colour=(), plan=None, goal=None):
    return Context((0.0, 0.0, 0.0), np.array(stereo, float).reshape(-1, 2), np.array(colour, float).reshape(-1, 2),
                   plan, goal)


def arbiter_for(name: str, settings: dict | None = None) -> Arbiter:
    return Arbiter(mode(name).build_controllers(settings))


def index_of(deg: float) -> int:
    return int(np.argmin(np.abs(ACTIONS - math.radians(deg))))


def test_72_actions_at_5_degrees_over_minus_pi_pi():
    assert len(ACTIONS) == 72
    assert ACTIONS[0] > -math.pi and ACTIONS[-1] == pytest.approx(math.pi)
    assert np.allclose(np.diff(ACTIONS), math.radians(5))


def test_turning_in_place_swings_the_tail_into_an_obstacle_the_circle_misses():
    # a rock 0.6 m to the robot's right-rear: outside the 0.30 m optimistic circle, inside the tail's sweep
    rock = [(-0.45, -0.45)]
    assert math.hypot(*rock[0]) > LAGR.optimistic_radius_m
    veto = Veto("stereo")
    mask = veto.with_margin.blocked(np.array(rock))
    assert mask[index_of(90)], "turning left swings the tail right, into the rock"
    assert not mask[index_of(0)], "driving straight on is free"


def test_a_free_direction_is_not_vetoed_and_a_blocked_one_is():
    veto = Veto("stereo")
    ahead = np.array([(0.8, 0.0)])  # 0.8 m straight ahead
    mask = veto.with_margin.blocked(ahead)
    assert mask[index_of(0)]
    assert not mask[index_of(-90)] and not mask[index_of(90)], "turning aside keeps the tail clear of it"
    assert mask[index_of(180)], "turning round swings the 0.9 m tail through it"


@settings(max_examples=60, deadline=None)
@given(points=st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), max_size=30),
       plan=st.floats(-math.pi, math.pi))
def test_the_arbiter_never_picks_a_vetoed_action(points, plan):
    decision = arbiter_for("feedback").decide(ctx(stereo=points, plan=plan))
    if decision.index >= 0 and decision.v > 0:
        assert not decision.vetoed[decision.index]
    if decision.vetoed.all():
        assert decision.v <= 0.0, "never forward into a veto"
        if decision.v < 0:
            assert decision.reversing and decision.omega == 0.0, "backing out is straight"


def test_votes_follow_the_plan_and_avoid_obstacles():
    tree = [(1.6 + 0.05 * i, 0.05 * j) for i in range(-1, 2) for j in range(-2, 2)]  # a trunk as stereo cells
    decision = arbiter_for("planner-reactive").decide(ctx(stereo=tree, plan=0.0))
    assert abs(ACTIONS[decision.index]) > 0, "an obstacle ahead pushes the choice aside"
    free = arbiter_for("planner-reactive").decide(ctx(plan=math.radians(30)))
    assert ACTIONS[free.index] == pytest.approx(math.radians(30))
    assert free.omega > 0


def test_many_far_wall_cells_do_not_outvote_the_plan():
    # inside a U (hundreds of stereo and colour cells 2.2-3.4 m away): the plan points ahead-left
    # at the back wall's end; a sum of every cell's vote pushed the choice 35 deg off it
    xs = np.arange(-2.0, 2.4, 0.05)
    walls = [(x, 3.4) for x in xs] + [(x, -2.2) for x in xs] + [(2.4, y) for y in np.arange(-0.2, 3.4, 0.05)]
    decision = arbiter_for("planner-reactive").decide(ctx(stereo=walls, colour=walls, plan=math.radians(15)))
    assert abs(ACTIONS[decision.index] - math.radians(15)) <= math.radians(10), \
        f"chose {math.degrees(ACTIONS[decision.index]):.0f} deg against a plan at 15 deg"


def test_modes_use_the_paper_s_controllers():
    assert [c.name for c in mode("planner-only").build_controllers()] == ["follow-plan"]
    assert "goal-heading" in [c.name for c in mode("reactive-only").build_controllers()]
    assert "follow-plan" not in [c.name for c in mode("reactive-only").build_controllers()]
    assert "veto-stereo" in [c.name for c in mode("feedback").build_controllers()]
    assert [m.feedback for m in MODES.values()].count(True) == 1 and mode("feedback").feedback
    assert not mode("reactive-only").plans
    assert mode("pessimistic").inflation_m(LAGR) > mode("feedback").inflation_m(LAGR)
    with pytest.raises(ValueError, match="unknown mode 'yolo'; modes: planner-only"):
        mode("yolo")


def test_the_arbiter_combines_any_controller_without_knowing_it():
    class LeftOnly:
        name = "left-only"

        def evaluate(self, ctx):
            return np.where(ACTIONS > 0, 1.0, 0.0), ACTIONS <= 0

    decision = Arbiter([LeftOnly()]).decide(ctx())
    assert ACTIONS[decision.index] > 0 and decision.vetoed.sum() == (ACTIONS <= 0).sum()
    assert decision.omega > 0


def gap_world(grid: GridSpec, mapper: Mapper, gap: float):
    """Two walls along x = 3 with a gap of ``gap`` metres at y = 0, as stereo would map them."""
    ys = np.concatenate([np.arange(gap / 2, 4.0, 0.05), -np.arange(gap / 2, 4.0, 0.05)])
    xs = np.full(len(ys), 3.0)
    mapper.add_terrain(xs, ys, np.ones(len(ys)), np.full(len(ys), 0.4), np.ones(len(ys)))
    return np.stack([xs, ys], -1)


def test_feedback_closes_a_too_narrow_gap_and_the_plan_goes_around():
    grid = GridSpec.centred(20.0)
    mapper = Mapper(grid)
    walls = gap_world(grid, mapper, gap=0.8)  # the circle (0.6) passes, the body + margin (0.9) does not
    planner = GridPlanner(grid, mapper.cost)
    planner.update(*np.nonzero(mapper.cost.T != 255))
    planner.set_goal(8.0, 0.0, (0.0, 0.0))
    pose = (1.8, 0.0, 0.0)
    path = planner.plan(pose[:2])
    assert path is not None and np.abs(path[np.argmin(np.abs(path[:, 0] - 3.0)), 1]) < 0.2, "through the gap"
    arbiter, feedback = arbiter_for("feedback"), Feedback()
    for cycle in range(60):
        now = cycle * 0.5
        rel = walls - np.array(pose[:2])
        direction = math.atan2(path[min(10, len(path) - 1), 1] - pose[1], path[min(10, len(path) - 1), 0] - pose[0])
        decision = arbiter.decide(Context(pose, rel, np.zeros((0, 2)), direction, None))
        point = feedback.point(now, decision, pose, path, walls)
        if point is None:
            continue
        planner.update(*mapper.add_feedback(*point, feedback.params.radius_m))
        path = planner.plan(pose[:2])
        if path is None or np.abs(path[np.argmin(np.abs(path[:, 0] - 3.0)), 1]) > 1.0:
            break
    assert path is not None, "a way around exists"
    assert np.abs(path[np.argmin(np.abs(path[:, 0] - 3.0)), 1]) > 3.5, "the repaired plan goes around the wall"
    assert feedback.points <= 15, f"closed within a bounded number of cycles ({feedback.points} points)"


def test_pessimistic_planner_finds_no_path_through_a_body_sized_gap():
    grid = GridSpec.centred(20.0)
    mapper = Mapper(grid)
    ys = np.concatenate([np.arange(0.55, 9.9, 0.05), -np.arange(0.55, 9.9, 0.05)])  # 1.1 m gap, wall spans the map
    mapper.add_terrain(np.full(len(ys), 3.0), ys, np.ones(len(ys)), np.full(len(ys), 0.4), np.ones(len(ys)))
    for inflation, expect in ((LAGR.optimistic_radius_m, True), (LAGR.circumscribed_radius_m, False)):
        planner = GridPlanner(grid, mapper.cost, inflation)
        planner.set_goal(8.0, 0.0, (0.0, 0.0))
        assert (planner.plan((0.0, 0.0)) is not None) == expect


@pytest.mark.parametrize("edge, passable", [(0.35, True), (0.25, False)])
def test_optimistic_circle_passes_where_it_only_touches_the_mapped_cells(edge, passable):
    # the cul-de-sac's 0.80 m opening with its log tips mapped one cell in on each side:
    # obstacle cell centres 0.70 m apart leave the 0.60 m circle touching both, not hitting
    grid = GridSpec.centred(20.0)
    mapper = Mapper(grid)
    ys = np.concatenate([np.arange(edge, 9.9, 0.1), -np.arange(edge, 9.9, 0.1)])
    mapper.add_terrain(np.full(len(ys), 3.05), ys, np.ones(len(ys)), np.full(len(ys), 0.4), np.ones(len(ys)))
    planner = GridPlanner(grid, mapper.cost, LAGR.optimistic_radius_m)
    planner.set_goal(8.0, 0.0, (0.0, 0.0))
    assert (planner.plan((0.0, 0.0)) is not None) == passable


def test_controller_weights_come_from_configuration():
    configured = arbiter_for("feedback", {"follow-plan": {"weight": 2.5}, "veto-stereo": {"margin_m": 0.3}})
    follow = next(c for c in configured.controllers if c.name == "follow-plan")
    veto = next(c for c in configured.controllers if c.name == "veto-stereo")
    assert follow.weight == 2.5 and veto.margin == 0.3
    for bad, message in (({"fly": {}}, "unknown controller"), ({"follow-plan": {"wait": 1}}, "unknown parameter"),
                         ({"follow-plan": {"weight": "big"}}, "must be a number")):
        with pytest.raises(ValueError, match=message):
            mode("feedback").build_controllers(bad)


def test_a_robot_already_inside_its_margin_may_back_out_but_not_go_deeper():
    from planner_host.controllers import ACTIONS, Context, Veto

    veto = Veto("stereo")
    # a tree trunk 0.1 m off the front-left corner: inside the 0.15 m margin, outside the body
    trunk = np.array([[0.2 + 0.05 * math.cos(a), 0.35 + 0.05 * math.sin(a)] for a in np.linspace(0, 2 * math.pi, 12)])
    _, vetoed = veto.evaluate(Context((0.0, 0.0, 0.0), trunk, np.zeros((0, 2)), None, 0.0))
    assert not vetoed.all(), "some way out must stay open"
    assert vetoed[np.argmin(np.abs(ACTIONS - math.radians(45)))], "not towards the trunk"
    assert vetoed[np.argmin(np.abs(ACTIONS))], "not past it, closer than the margin"
    away = (ACTIONS > math.radians(-60)) & (ACTIONS < math.radians(-10))  # turning right, short of sweeping
    assert not vetoed[away].all(), "turning away and leaving is allowed"  # the tail into the trunk


def _corridor(behind_closed: bool) -> np.ndarray:
    """A dead-end corridor just wider than the body with margin; its end 0.3 m ahead of the bumper."""
    xs = np.arange(-2.0, LAGR.front_m + 0.3, 0.05)
    walls = [np.column_stack([xs, np.full_like(xs, side * 0.47)]) for side in (-1, 1)]
    ys = np.arange(-0.47, 0.48, 0.05)
    walls.append(np.column_stack([np.full_like(ys, LAGR.front_m + 0.3), ys]))
    if behind_closed:
        walls.append(np.column_stack([np.full_like(ys, -LAGR.rear_m - 0.3), ys]))
    return np.vstack(walls)


def test_a_robot_wedged_at_a_dead_end_backs_straight_out_the_way_it_came():
    arbiter = arbiter_for("feedback")
    d = arbiter.decide(ctx(stereo=_corridor(behind_closed=False), plan=0.0, goal=0.0))
    assert d.vetoed.all(), "every turn sweeps a wall, every way ahead is shut"
    assert d.reversing and d.v < 0 and d.omega == 0.0


def test_a_robot_boxed_in_on_every_side_stands_still():
    arbiter = arbiter_for("feedback")
    d = arbiter.decide(ctx(stereo=_corridor(behind_closed=True), plan=0.0, goal=0.0))
    assert d.vetoed.all()
    assert not d.reversing and d.v == 0.0 and d.omega == 0.0


def test_a_wedged_robot_marks_no_feedback_and_never_right_under_itself():
    feedback = Feedback()
    path = np.column_stack([np.linspace(0.0, 3.0, 31), np.zeros(31)])
    walls = _corridor(behind_closed=False)  # robot frame = map frame here (pose at the origin)
    wedged = arbiter_for("feedback").decide(ctx(stereo=walls, plan=0.0, goal=0.0))
    assert wedged.vetoed.all() and wedged.plan_vetoed
    assert feedback.point(0.0, wedged, (0.0, 0.0, 0.0), path, walls) is None, "the wedge is not the plan's fault"
    # a plan vetoed with other ways open: the point goes ahead, never within half a metre of the robot
    log = np.column_stack([np.full(9, 0.6), np.linspace(-0.2, 0.2, 9)])
    blocked = arbiter_for("feedback").decide(ctx(stereo=log, plan=0.0, goal=0.0))
    assert blocked.plan_vetoed and not blocked.vetoed.all()
    point = feedback.point(1.0, blocked, (0.0, 0.0, 0.0), path, log)
    assert point is not None and math.hypot(*point) >= feedback.params.min_ahead_m


def test_forgetting_feedback_points_that_wall_the_robot_in_opens_the_way_again():
    grid = GridSpec.centred(20.0)
    mapper = Mapper(grid)
    planner = GridPlanner(grid, mapper.cost)
    planner.set_goal(8.0, 0.0, (0.0, 0.0))
    for a in np.linspace(0, 2 * math.pi, 40, endpoint=False):  # a ring of points 0.7 m round the robot
        planner.update(*mapper.add_feedback(0.7 * math.cos(a), 0.7 * math.sin(a), 0.1))
    assert planner.plan((0.0, 0.0)) is None
    planner.update(*mapper.clear_feedback())
    assert not mapper.feedback.any()
    assert planner.plan((0.0, 0.0)) is not None


def test_colour_alone_makes_cells_dear_to_the_planner_but_never_impassable():
    """A wall of confident 'obstacle colour' with a way round 6 m long: the planner goes through
    it (colour is a cost), and a wall just as dear but only 1 m of detour away is avoided."""
    grid = GridSpec.centred(20.0)
    mapper = Mapper(grid)
    ys = np.arange(-9.5, 9.5, 0.1)
    planner = GridPlanner(grid, mapper.cost)
    planner.update(*mapper.add_colour(np.full(len(ys), 3.0), ys, np.full(len(ys), 0.95), np.ones(len(ys))))
    assert (mapper.cost[mapper.cost != 255] < 254).all(), "no colour cell is lethal"
    planner.set_goal(8.0, 0.0, (0.0, 0.0))
    path = planner.plan((0.0, 0.0))
    assert path is not None and np.abs(path[:, 1]).max() < 1.0, "straight through the dear cells"
    mapper2 = Mapper(grid)
    short = np.arange(-0.5, 0.5, 0.1)
    planner2 = GridPlanner(grid, mapper2.cost)
    planner2.update(*mapper2.add_colour(np.full(len(short), 3.0), short, np.full(len(short), 0.95),
                                        np.ones(len(short))))
    planner2.set_goal(8.0, 0.0, (0.0, 0.0))
    around = planner2.plan((0.0, 0.0))
    ix, iy = grid.index(around[:, 0], around[:, 1])
    assert (mapper2.colour[iy, ix] == 255).all(), "round a short dear wall, over no coloured cell"


def test_repaired_planner_costs_equal_costs_computed_afresh():
    """Inflation and the dearer ground near obstacles reach 0.8 m: the window repaired after each
    map change must give the costs a planner built on the final map has."""
    rng = np.random.default_rng(3)
    grid = GridSpec.centred(12.0)
    mapper = Mapper(grid)
    planner = GridPlanner(grid, mapper.cost)
    for _ in range(30):
        x, y = rng.uniform(-5, 5, 2)
        n = int(rng.integers(1, 20))
        xs, ys = x + rng.normal(0, 0.3, n), y + rng.normal(0, 0.3, n)
        kind = rng.integers(0, 2, n)  # ground or obstacle
        planner.update(*mapper.add_terrain(xs, ys, kind, np.full(n, 0.4), np.ones(n)))
    fresh = GridPlanner(grid, mapper.cost)
    same = (planner.cost == fresh.cost) | (np.isinf(planner.cost) & np.isinf(fresh.cost))
    assert same.all() or np.allclose(planner.cost[~same], fresh.cost[~same], atol=1e-5)


def test_the_plan_keeps_its_distance_from_a_corner_where_there_is_room():
    grid = GridSpec.centred(20.0)
    mapper = Mapper(grid)
    ys = np.arange(-9.5, 0.0, 0.05)  # a wall from the south up to y = 0, in the way at x = 3
    mapper.add_terrain(np.full(len(ys), 3.0), ys, np.ones(len(ys)), np.full(len(ys), 0.4), np.ones(len(ys)))
    planner = GridPlanner(grid, mapper.cost)
    planner.set_goal(6.0, -2.0, (0.0, -2.0))
    path = planner.plan((0.0, -2.0))
    assert path is not None
    d = np.hypot(path[:, 0] - 3.0, path[:, 1] - 0.0).min()
    assert d >= 0.5, f"the plan rounds the wall's end {d:.2f} m from it, not grazing it at 0.3 m"


def test_no_plan_leaves_the_operating_area():
    """A wall with a body-sized gap that ends inside the map: round its end is a way, unless the
    operating area (the world's bounds) ends first."""
    grid = GridSpec.centred(30.0)
    mapper = Mapper(grid)
    ys = np.concatenate([np.arange(0.55, 8.0, 0.05), -np.arange(0.55, 8.0, 0.05)])
    mapper.add_terrain(np.full(len(ys), 3.0), ys, np.ones(len(ys)), np.full(len(ys), 0.4), np.ones(len(ys)))
    for area, expect in ((None, True), ((-5.0, -7.5, 12.0, 7.5), False)):
        planner = GridPlanner(grid, mapper.cost, LAGR.circumscribed_radius_m, area=area)
        planner.set_goal(8.0, 0.0, (0.0, 0.0))
        path = planner.plan((0.0, 0.0))
        assert (path is not None) == expect, area
        if path is not None:
            assert np.abs(path[:, 1]).max() > 8.0, "round the wall's end"


def test_an_obstacle_seen_long_ago_gets_a_wider_margin_yet_the_robot_may_drive_on():
    # a wall along the right side, 0.25 m from the body: outside the 0.15 m margin, but seen
    # 20 s ago the pose may have drifted 0.3 m since (the margin grows by 0.015 m/s to 0.15 m)
    half = LAGR.width_m / 2
    wall = np.array([[x, -(half + 0.25)] for x in np.arange(-LAGR.rear_m, 0.05, 0.05)])
    veto = Veto("stereo")

    def vetoed(age):
        return veto.evaluate(Context((0.0, 0.0, 0.0), wall, np.zeros((0, 2)), None, None,
                                     np.full(len(wall), age), None))[1]

    fresh, old = vetoed(0.0), vetoed(20.0)
    assert (old & ~fresh).any(), "an old wall vetoes turns a fresh one allows"
    assert not (fresh & ~old).any()
    assert not old[index_of(0)], "driving on along it stays open"
    assert np.array_equal(fresh, veto.evaluate(ctx(stereo=wall))[1]), "no ages: as seen just now"


def test_a_plan_between_a_free_and_a_vetoed_action_is_not_vetoed():
    # a 1.10 m gap 0.8 m ahead: only the straight line fits the body plus margin. A plan 3 deg
    # off it lies between the free 0 deg and the vetoed 5 deg action: drivable, no feedback
    walls = np.array([(x, side * y) for x in np.arange(0.8, 1.25, 0.1) for y in (0.55, 0.65) for side in (1, -1)])
    for plan_deg, expect in ((3.0, False), (-3.0, False), (0.0, False), (5.0, True)):
        decision = arbiter_for("feedback").decide(ctx(stereo=walls, plan=math.radians(plan_deg)))
        assert decision.plan_vetoed is expect, plan_deg
        assert ACTIONS[decision.index] == pytest.approx(0.0)


def test_hazards_round_a_pessimistic_robot_wall_it_in_and_forgetting_those_near_it_frees_it():
    """Slips reported along the robot's track in mud: grown by the 0.81 m circle they block every
    cell round it, and the cells under it that the planner always leaves drivable do not reach
    past them. Forgetting the hazards within reach of the robot (what the planning host does
    when no way is left) opens the way; hazards further off stay."""
    grid = GridSpec.centred(20.0)
    mapper = Mapper(grid)
    for x in np.arange(-0.4, 0.45, 0.2):
        mapper.add_hazard(x, 0.0)
    mapper.add_hazard(5.0, 3.0)
    planner = GridPlanner(grid, mapper.cost, LAGR.circumscribed_radius_m)
    planner.set_goal(8.0, 0.0, (0.0, 0.0))
    assert planner.plan((0.0, 0.0)) is None, "walled in by its own hazards"
    reach = LAGR.circumscribed_radius_m + LAGR.optimistic_radius_m + grid.resolution
    ix, iy = mapper.clear_hazards_near(0.0, 0.0, reach)
    assert len(ix) > 0
    planner.update(ix, iy)
    assert planner.plan((0.0, 0.0)) is not None
    assert mapper.hazard[grid.index(5.0, 3.0)[::-1]], "a hazard out of reach is kept"
    assert not mapper.hazard[grid.index(0.2, 0.0)[::-1]]


def test_near_obstacles_the_robot_turns_slowly_so_its_run_on_stays_small():
    """A turn at 1.5 rad/s runs on about 35° after the stop; near an obstacle the body turns
    at 0.6 rad/s (about 15°), in the open at full rate."""
    arbiter = arbiter_for("planner-reactive")
    behind = math.radians(120.0)
    in_open = arbiter.decide(ctx(plan=behind))
    assert in_open.omega == pytest.approx(arbiter.drive.max_yaw_rate)
    beside_the_tail = [(-1.3, -0.6)]  # clear of the turn, but within 0.5 m of the circle it sweeps
    near = arbiter.decide(ctx(stereo=beside_the_tail, plan=behind))
    assert not near.vetoed[near.index]
    assert near.omega == pytest.approx(arbiter.drive.near_yaw_rate)
    far = arbiter.decide(ctx(stereo=[(-3.0, -0.6)], plan=behind))
    assert far.omega == pytest.approx(arbiter.drive.max_yaw_rate)
