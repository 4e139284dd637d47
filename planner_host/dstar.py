"""D* Lite (Koenig & Likhachev, 2002) on an 8-connected grid, compiled with numba.

The search runs backwards from the goal, so when cells change cost or the
robot moves, only the affected part of the search is repaired instead of
planning from scratch — the paper's "incrementally updates its planned path".

Costs: ``cost[y, x] >= 1`` multiplies the length of a step into or out of a
cell (the mean of both cells); ``inf`` blocks a cell. A diagonal step may
not cut the corner of a blocked cell. The heuristic is the octile distance,
admissible because every cost is at least 1.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

INF = np.inf
SQRT2 = math.sqrt(2.0)
_DX = np.array([1, -1, 0, 0, 1, 1, -1, -1], dtype=np.int64)
_DY = np.array([0, 0, 1, -1, 1, -1, 1, -1], dtype=np.int64)
_STEP = np.array([1.0, 1.0, 1.0, 1.0, SQRT2, SQRT2, SQRT2, SQRT2])


@njit(cache=True)
def _octile(ax, ay, bx, by):
    dx = abs(ax - bx)
    dy = abs(ay - by)
    return (dx + dy) + (SQRT2 - 2.0) * min(dx, dy)


@njit(cache=True)
def _edge(cost, ux, uy, k, h, w):
    """Cost of the step from (ux, uy) in direction k; inf if blocked or off the grid."""
    vx = ux + _DX[k]
    vy = uy + _DY[k]
    if vx < 0 or vy < 0 or vx >= w or vy >= h:
        return INF
    cu = cost[uy, ux]
    cv = cost[vy, vx]
    if cu == INF or cv == INF:
        return INF
    if k >= 4 and (cost[uy, vx] == INF or cost[vy, ux] == INF):
        return INF  # no cutting corners
    return _STEP[k] * 0.5 * (cu + cv)


KEY_QUANTUM = 1e-7
_PER_QUANTUM = 1e7


@njit(cache=True)
def _quantise(value):
    # Keys that are equal on paper (g + h + km reached by different sums) differ in
    # their last bits; the queue, the stale-entry test and the stopping test must all
    # see them as equal, or the search stops with a stale start cost. Snap to a grid.
    if value == INF:
        return value
    return math.floor(value * _PER_QUANTUM + 0.5) * KEY_QUANTUM


@njit(cache=True)
def _key(g, rhs, idx, sx, sy, km, w):
    m = min(g[idx], rhs[idx])
    x = idx % w
    y = idx // w
    return (_quantise(m + _octile(x, y, sx, sy) + km), m)  # k2 = g or rhs itself: no sum to disagree on


# The priority queue: a binary min-heap of (k1, k2, cell) held in plain arrays —
# (k1, k2, idx, size[1]) — so that every compiled function caches on disk (a
# jitclass would not, and the planner would spend seconds compiling at each start).
# Entries go stale and are never removed one by one; when the arrays fill up the heap
# is compacted to one fresh entry per inconsistent cell, which always fits, because
# the capacity is the number of cells.


def _new_heap(cells: int, capacity: int | None = None):
    # One fresh entry per inconsistent cell fits after a compaction, and a push needs one more.
    capacity = max(cells + 1, capacity or cells + 16)
    return (np.empty(capacity, np.float64), np.empty(capacity, np.float64), np.empty(capacity, np.int64),
            np.zeros(1, np.int64))


@njit(cache=True)
def _less(heap, a, b):
    k1, k2 = heap[0], heap[1]
    return k1[a] < k1[b] or (k1[a] == k1[b] and k2[a] < k2[b])


@njit(cache=True)
def _swap(heap, a, b):
    k1, k2, idx = heap[0], heap[1], heap[2]
    k1[a], k1[b] = k1[b], k1[a]
    k2[a], k2[b] = k2[b], k2[a]
    idx[a], idx[b] = idx[b], idx[a]


@njit(cache=True)
def _sift_down(heap, i, size):
    while True:
        left = 2 * i + 1
        if left >= size:
            return
        child = left
        if left + 1 < size and _less(heap, left + 1, left):
            child = left + 1
        if _less(heap, child, i):
            _swap(heap, child, i)
            i = child
        else:
            return


@njit(cache=True)
def _compact(heap, g, rhs, sx, sy, km, w):
    k1, k2, idx, size = heap
    seen = np.zeros(len(g), np.bool_)
    m = 0
    for i in range(size[0]):
        u = idx[i]
        if g[u] != rhs[u] and not seen[u]:
            seen[u] = True
            a, b = _key(g, rhs, u, sx, sy, km, w)
            k1[m], k2[m], idx[m] = a, b, u
            m += 1
    size[0] = m
    for i in range(m // 2 - 1, -1, -1):
        _sift_down(heap, i, m)


@njit(cache=True)
def _hpush(heap, a, b, u, g, rhs, sx, sy, km, w):
    k1, k2, idx, size = heap
    if size[0] == len(k1):
        _compact(heap, g, rhs, sx, sy, km, w)
    i = size[0]
    k1[i], k2[i], idx[i] = a, b, u
    size[0] = i + 1
    while i > 0:
        parent = (i - 1) // 2
        if _less(heap, i, parent):
            _swap(heap, i, parent)
            i = parent
        else:
            break


@njit(cache=True)
def _hpop(heap):
    k1, k2, idx, size = heap
    a, b, u = k1[0], k2[0], idx[0]
    size[0] -= 1
    last = size[0]
    if last > 0:
        k1[0], k2[0], idx[0] = k1[last], k2[last], idx[last]
        _sift_down(heap, 0, last)
    return a, b, u


@njit(cache=True)
def _update_vertex(cost, g, rhs, heap, idx, goal, sx, sy, km, h, w):
    if idx != goal:
        ux = idx % w
        uy = idx // w
        best = INF
        for k in range(8):
            c = _edge(cost, ux, uy, k, h, w)
            if c < INF:
                v = (uy + _DY[k]) * w + ux + _DX[k]
                if c + g[v] < best:
                    best = c + g[v]
        rhs[idx] = best
    if g[idx] != rhs[idx]:
        k1, k2 = _key(g, rhs, idx, sx, sy, km, w)
        _hpush(heap, k1, k2, idx, g, rhs, sx, sy, km, w)


@njit(cache=True)
def _update_around(cost, g, rhs, heap, idx, goal, sx, sy, km, h, w):
    ux = idx % w
    uy = idx // w
    _update_vertex(cost, g, rhs, heap, idx, goal, sx, sy, km, h, w)
    for k in range(8):
        vx = ux + _DX[k]
        vy = uy + _DY[k]
        if 0 <= vx < w and 0 <= vy < h:
            _update_vertex(cost, g, rhs, heap, vy * w + vx, goal, sx, sy, km, h, w)


@njit(cache=True)
def _set_costs(cost, g, rhs, heap, xs, ys, values, goal, sx, sy, km, h, w):
    changed = 0
    for i in range(len(xs)):
        x, y = xs[i], ys[i]
        if cost[y, x] == values[i]:
            continue
        cost[y, x] = values[i]
        changed += 1
        _update_around(cost, g, rhs, heap, y * w + x, goal, sx, sy, km, h, w)
    return changed


@njit(cache=True)
def _compute(cost, g, rhs, heap, goal, start, km, h, w, limit):
    sx = start % w
    sy = start // w
    expanded = 0
    while heap[3][0] > 0:
        ks = _key(g, rhs, start, sx, sy, km, w)
        if not ((heap[0][0], heap[1][0]) <= ks or rhs[start] != g[start]):
            break
        k1, k2, u = _hpop(heap)
        if g[u] == rhs[u]:
            continue  # consistent: a stale entry
        knew = _key(g, rhs, u, sx, sy, km, w)
        if (k1, k2) < knew:
            _hpush(heap, knew[0], knew[1], u, g, rhs, sx, sy, km, w)
            continue
        if (k1, k2) > knew:
            continue  # a fresher entry for u is in the heap
        expanded += 1
        if expanded > limit:
            return -1
        ux = u % w
        uy = u // w
        if g[u] > rhs[u]:
            g[u] = rhs[u]
            # u got cheaper: a neighbour's best way may now lead through u (edges are symmetric)
            for k in range(8):
                c = _edge(cost, ux, uy, k, h, w)
                if c < INF:
                    v = (uy + _DY[k]) * w + ux + _DX[k]
                    if v != goal and c + g[u] < rhs[v]:
                        rhs[v] = c + g[u]
                        if g[v] != rhs[v]:
                            kk = _key(g, rhs, v, sx, sy, km, w)
                            _hpush(heap, kk[0], kk[1], v, g, rhs, sx, sy, km, w)
        else:
            g_old = g[u]
            g[u] = INF
            _update_vertex(cost, g, rhs, heap, u, goal, sx, sy, km, h, w)
            # neighbours whose best way led through u must look again
            for k in range(8):
                c = _edge(cost, ux, uy, k, h, w)
                if c < INF:
                    v = (uy + _DY[k]) * w + ux + _DX[k]
                    if v != goal and rhs[v] == c + g_old:
                        _update_vertex(cost, g, rhs, heap, v, goal, sx, sy, km, h, w)
    return expanded


@njit(cache=True)
def _extract(cost, g, rhs, start, goal, h, w, max_len):
    path = np.empty(max_len, dtype=np.int64)
    n = 0
    u = start
    path[n] = u
    n += 1
    while u != goal and n < max_len:
        ux = u % w
        uy = u // w
        best = INF
        best_v = -1
        for k in range(8):
            c = _edge(cost, ux, uy, k, h, w)
            if c < INF:
                v = (uy + _DY[k]) * w + ux + _DX[k]
                gv = min(g[v], rhs[v])  # an overconsistent cell's rhs already holds its better cost
                if c + gv < best:
                    best = c + gv
                    best_v = v
        if best_v < 0 or best == INF:
            return path[:0]
        u = best_v
        path[n] = u
        n += 1
    if u != goal:
        return path[:0]
    return path[:n]


class DStarLite:
    """Incremental shortest paths to one goal on a cost grid (see module docstring)."""

    def __init__(self, cost: np.ndarray, goal: tuple[int, int], start: tuple[int, int],
                 queue_capacity: int | None = None) -> None:
        self.cost = np.array(cost, dtype=np.float64)  # a copy: set_costs must not change the caller's grid
        self.h, self.w = self.cost.shape
        self.goal = self._index(goal)
        self.start = self._index(start)
        self.last_start = self.start
        self.km = 0.0
        n = self.h * self.w
        self.g = np.full(n, INF)
        self.rhs = np.full(n, INF)
        self.rhs[self.goal] = 0.0
        self.heap = _new_heap(n, queue_capacity)
        sx, sy = start
        k1, k2 = _key(self.g, self.rhs, self.goal, sx, sy, 0.0, self.w)
        _hpush(self.heap, k1, k2, self.goal, self.g, self.rhs, sx, sy, 0.0, self.w)
        self.expanded = 0

    def _index(self, cell: tuple[int, int]) -> int:
        x, y = cell
        if not (0 <= x < self.w and 0 <= y < self.h):
            raise ValueError(f"cell {cell} is outside the {self.w}x{self.h} grid")
        return y * self.w + x

    def plan(self, limit: int = 1 << 62) -> np.ndarray:
        """Repair the search and return the path as an N×2 array of (x, y) cells; empty if none."""
        self.expanded = _compute(self.cost, self.g, self.rhs, self.heap, self.goal, self.start, self.km, self.h,
                                 self.w, limit)
        if self.g[self.start] == INF and self.rhs[self.start] == INF:
            return np.zeros((0, 2), dtype=np.int64)
        longest = 4 * (self.h + self.w) + self.h * self.w // 8 + 16
        idx = _extract(self.cost, self.g, self.rhs, self.start, self.goal, self.h, self.w, longest)
        return np.stack([idx % self.w, idx // self.w], -1)

    def path_cost(self) -> float:
        return float(self.rhs[self.start] if self.rhs[self.start] < self.g[self.start] else self.g[self.start])

    def move_start(self, start: tuple[int, int]) -> None:
        new = self._index(start)
        if new == self.start:
            return
        lx, ly = self.last_start % self.w, self.last_start // self.w
        self.km += _octile(lx, ly, start[0], start[1])
        self.last_start = new
        self.start = new

    def set_costs(self, cells: np.ndarray, values: np.ndarray) -> None:
        """Change the cost of cells (N×2 of x, y) to ``values``; the next ``plan`` repairs."""
        sx, sy = self.start % self.w, self.start // self.w
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        values = np.asarray(values, dtype=np.float64).reshape(-1)
        if len(cells) != len(values):
            raise ValueError("one value per cell")
        if len(cells) and (cells.min() < 0 or cells[:, 0].max() >= self.w or cells[:, 1].max() >= self.h):
            raise ValueError("cells outside the grid")
        _set_costs(self.cost, self.g, self.rhs, self.heap, np.ascontiguousarray(cells[:, 0]),
                   np.ascontiguousarray(cells[:, 1]), values, self.goal, sx, sy, self.km, self.h, self.w)


def warm_up() -> None:
    """Load (or, the first time on a machine, compile) every kernel on a tiny grid,
    so the host's first real plan does not stall its control loop."""
    d = DStarLite(np.ones((4, 4)), (0, 0), (3, 3))
    d.plan()
    d.set_costs(np.array([[1, 1]]), np.array([INF]))
    d.move_start((1, 0))
    d.plan()
