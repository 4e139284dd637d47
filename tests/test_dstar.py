"""D* Lite against a reference Dijkstra on random grids, before and after
random incremental changes (costs and the robot's position)."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner_host.dstar import DStarLite

MOVES = [(1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0), (1, 1, math.sqrt(2)), (1, -1, math.sqrt(2)),
         (-1, 1, math.sqrt(2)), (-1, -1, math.sqrt(2))]


def edge(cost, x, y, dx, dy, step):
    h, w = cost.shape
    vx, vy = x + dx, y + dy
    if not (0 <= vx < w and 0 <= vy < h) or math.isinf(cost[y, x]) or math.isinf(cost[vy, vx]):
        return math.inf
    if dx and dy and (math.isinf(cost[y, vx]) or math.isinf(cost[vy, x])):
        return math.inf
    return step * 0.5 * (cost[y, x] + cost[vy, vx])


def dijkstra(cost, start, goal):
    dist = {start: 0.0}
    queue = [(0.0, start)]
    while queue:
        d, (x, y) = heapq.heappop(queue)
        if (x, y) == goal:
            return d
        if d > dist[(x, y)]:
            continue
        for dx, dy, step in MOVES:
            c = edge(cost, x, y, dx, dy, step)
            if c < math.inf and d + c < dist.get((x + dx, y + dy), math.inf):
                dist[(x + dx, y + dy)] = d + c
                heapq.heappush(queue, (d + c, (x + dx, y + dy)))
    return math.inf


def path_length(cost, path):
    total = 0.0
    for (x0, y0), (x1, y1) in zip(path[:-1], path[1:], strict=True):
        dx, dy = x1 - x0, y1 - y0
        assert max(abs(dx), abs(dy)) == 1, "steps go to neighbours"
        total += edge(cost, x0, y0, dx, dy, math.hypot(dx, dy))
    return total


def random_grid(rng, size):
    cost = rng.choice([1.0, 1.0, 1.0, 2.0, 5.0], size=(size, size))
    cost[rng.random((size, size)) < 0.25] = math.inf
    return cost


def free_cell(rng, cost):
    free = np.argwhere(~np.isinf(cost))
    y, x = free[rng.integers(len(free))]
    return int(x), int(y)


def check(planner, cost, start, goal):
    path = planner.plan()
    expected = dijkstra(cost, start, goal)
    if math.isinf(expected):
        assert len(path) == 0
        return None
    assert len(path) and tuple(path[0]) == start and tuple(path[-1]) == goal
    assert path_length(cost, [tuple(p) for p in path]) == pytest.approx(expected)
    assert planner.path_cost() == pytest.approx(expected)
    return path


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), size=st.integers(4, 18))
def test_paths_equal_dijkstra_on_random_grids(seed, size):
    rng = np.random.default_rng(seed)
    cost = random_grid(rng, size)
    start, goal = free_cell(rng, cost), free_cell(rng, cost)
    check(DStarLite(cost, goal, start), cost, start, goal)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), size=st.integers(5, 16), rounds=st.integers(1, 6))
def test_paths_equal_dijkstra_after_incremental_changes(seed, size, rounds):
    rng = np.random.default_rng(seed)
    cost = random_grid(rng, size)
    start, goal = free_cell(rng, cost), free_cell(rng, cost)
    planner = DStarLite(cost.copy(), goal, start)
    path = check(planner, cost, start, goal)
    for _ in range(rounds):
        if path is not None and len(path) > 2 and rng.random() < 0.5:  # the robot moves along its path
            start = tuple(int(v) for v in path[rng.integers(1, len(path) - 1)])
            planner.move_start(start)
        cells = np.argwhere(np.ones_like(cost, bool))[rng.choice(size * size, rng.integers(1, 8), replace=False)]
        cells = cells[:, ::-1]  # (x, y)
        values = rng.choice([1.0, 3.0, math.inf], size=len(cells))
        keep = [i for i, (x, y) in enumerate(cells) if (x, y) != start and (x, y) != goal]
        cells, values = cells[keep], values[keep]
        for (x, y), v in zip(cells, values, strict=True):
            cost[y, x] = v
        planner.set_costs(cells, values)
        path = check(planner, cost, start, goal)


def test_no_path_is_said_clearly():
    cost = np.ones((5, 5))
    cost[:, 2] = math.inf
    planner = DStarLite(cost, (4, 2), (0, 2))
    assert len(planner.plan()) == 0
    assert math.isinf(planner.path_cost())


def test_repairing_near_the_robot_is_much_cheaper_than_a_fresh_plan():
    """New obstacles appear where the sensors look: near the robot, far from the goal."""
    rng = np.random.default_rng(3)
    cost = np.ones((200, 200))
    cost[rng.random((200, 200)) < 0.2] = math.inf
    cost[0, 0] = cost[199, 199] = 1.0
    planner = DStarLite(cost.copy(), (199, 199), (0, 0))
    planner.plan()
    full = planner.expanded
    path = planner.plan()
    assert len(path)
    x, y = path[6]
    block = np.array([[x + dx, y + dy] for dx in (-1, 0, 1) for dy in (-1, 0, 1)])
    block = block[(block >= 0).all(1) & (block < 200).all(1)]
    planner.set_costs(block, np.full(len(block), math.inf))
    planner.plan()
    assert 0 < planner.expanded < full / 5


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_repairs_on_open_ground_with_many_equal_cost_paths(seed):
    """Open grids have many optimal paths whose keys tie; repairs must still be exact
    (this once caught a search stopping on a last-bit difference between equal keys)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 12))
    cost = np.ones((n, n))
    start, goal = (0, int(rng.integers(0, n))), (n - 1, int(rng.integers(0, n)))
    planner = DStarLite(cost.copy(), goal, start)
    planner.plan()
    for _ in range(3):
        k = int(rng.integers(1, 12))
        cells = np.stack([rng.integers(0, n, k), rng.integers(0, n, k)], -1)
        values = rng.choice([1.0, 1.5, 2.0, 3.0, math.inf], k)
        keep = [i for i in range(k) if tuple(cells[i]) not in (start, goal)]
        cells, values = cells[keep], values[keep]
        for (x, y), v in zip(cells, values, strict=True):  # repeated cells: the last value wins, as in set_costs
            cost[y, x] = v
        planner.set_costs(cells, values)
        check(planner, cost, start, goal)


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_repairs_around_a_moving_robot(seed):
    """The planner's real pattern: the robot moves along its plan and the cells around
    it change both ways (ground, colour costs, obstacles, the cost-20 cells under it)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 14))
    cost = np.ones((n, n))
    start = (int(rng.integers(0, n)), int(rng.integers(0, n)))
    goal = (int(rng.integers(0, n)), int(rng.integers(0, n)))
    if start == goal:
        return
    planner = DStarLite(cost.copy(), goal, start)
    path = planner.plan()
    for _ in range(6):
        if len(path) > 2 and rng.random() < 0.6:
            start = tuple(int(v) for v in path[rng.integers(1, len(path) - 1)])
            planner.move_start(start)
        k = int(rng.integers(1, 12))
        cells = np.stack([np.clip(start[0] + rng.integers(-3, 4, k), 0, n - 1),
                          np.clip(start[1] + rng.integers(-3, 4, k), 0, n - 1)], -1)
        values = rng.choice([1.0, 1.5, 2.0, 20.0, math.inf], k)
        keep = [i for i in range(k) if tuple(cells[i]) != goal]
        cells, values = cells[keep], values[keep]
        for (x, y), v in zip(cells, values, strict=True):
            cost[y, x] = v
        planner.set_costs(cells, values)
        if math.isinf(cost[start[1], start[0]]):
            path = planner.plan()
            continue  # standing on a blocked cell: no claim to check
        path = check(planner, cost, start, goal)
        path = path if path is not None else np.zeros((0, 2), int)


def test_many_repairs_on_a_small_grid_fill_and_compact_the_queue_without_changing_answers():
    # 6x6 cells and the smallest queue allowed (37 entries): repairs push more than that
    # at once, so the queue is compacted again and again; every answer must still be Dijkstra's.
    rng = np.random.default_rng(7)
    cost = random_grid(rng, 6)
    goal = free_cell(rng, cost)
    start = free_cell(rng, cost)
    planner = DStarLite(cost, goal, start, queue_capacity=1)
    assert len(planner.heap[0]) == 37
    peak = 0
    for _ in range(300):
        cells = rng.integers(0, 6, size=(3, 2))
        values = rng.choice([1.0, 3.0, math.inf], size=3)
        for (x, y), v in zip(cells, values, strict=True):
            if (int(x), int(y)) not in (goal, start):
                cost[y, x] = v
        keep = [i for i, (x, y) in enumerate(cells) if (int(x), int(y)) not in (goal, start)]
        planner.set_costs(cells[keep], values[keep])
        peak = max(peak, int(planner.heap[3][0]))
        path = check(planner, cost, start, goal)
        if path is not None and len(path) > 1:
            start = tuple(int(v) for v in path[1])
            planner.move_start(start)
    assert peak == 37, "the queue filled up (and was compacted)"
