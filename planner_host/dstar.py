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
def _sift_down(heap, i, size):
    k1, k2, idx = heap[0], heap[1], heap[2]
    a, b, u = k1[i], k2[i], idx[i]
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        r = child + 1
        if r < size and (k1[r] < k1[child] or (k1[r] == k1[child] and k2[r] < k2[child])):
            child = r
        if k1[child] < a or (k1[child] == a and k2[child] < b):
            k1[i], k2[i], idx[i] = k1[child], k2[child], idx[child]
            i = child
        else:
            break
    k1[i], k2[i], idx[i] = a, b, u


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
    size[0] = i + 1
    while i > 0:
        parent = (i - 1) // 2
        if a < k1[parent] or (a == k1[parent] and b < k2[parent]):
            k1[i], k2[i], idx[i] = k1[parent], k2[parent], idx[parent]
            i = parent
        else:
            break
    k1[i], k2[i], idx[i] = a, b, u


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
def _first_search_steps(cost, g, rhs, keys, cells, size, bound, goal, sx, sy, h, w):
    """The loop of :func:`_first_search` on its own queue (``keys``, ``cells``, ``size``),
    until it is done or the queue may not have room for one more expansion. Returns the
    queue's size, the bound, the expansions and whether it is done. (Growing the queue in
    here, reassigning its arrays inside the loop, made the whole loop twice as slow.)"""
    expanded = 0
    while size > 0:
        if size + 8 > len(keys):
            return size, bound, expanded, False
        f = keys[0]
        if f > bound:
            break
        u = cells[0]
        size -= 1
        if size > 0:  # pop: sift the last entry down from the root
            lf, lu = keys[size], cells[size]
            i = 0
            while True:
                child = 2 * i + 1
                if child >= size:
                    break
                if child + 1 < size and keys[child + 1] < keys[child]:
                    child += 1
                if keys[child] < lf:
                    keys[i], cells[i] = keys[child], cells[child]
                    i = child
                else:
                    break
            keys[i], cells[i] = lf, lu
        if g[u] < INF:
            continue  # expanded already (a consistent heuristic never reopens a cell): a stale entry
        gu = rhs[u]
        g[u] = gu
        expanded += 1
        ux = u % w
        uy = u // w
        if ux == sx and uy == sy:
            bound = f + KEY_QUANTUM  # f-ties at the start's key are expanded too, as D* Lite would
        for k in range(8):
            c = _edge(cost, ux, uy, k, h, w)
            if c < INF:
                vx = ux + _DX[k]
                vy = uy + _DY[k]
                v = vy * w + vx
                # An expanded cell is closed, as in any A*: a way to it found later can only be
                # shorter by rounding (the heuristic is consistent), and taking that would leave
                # thousands of cells inconsistent by an ulp for the first repair to redo.
                if v != goal and g[v] == INF and c + gu < rhs[v]:
                    rhs[v] = c + gu
                    fv = rhs[v] + _octile(vx, vy, sx, sy)
                    i = size
                    size += 1
                    while i > 0:  # push: sift up from a hole at the end
                        parent = (i - 1) // 2
                        if fv < keys[parent]:
                            keys[i], cells[i] = keys[parent], cells[parent]
                            i = parent
                        else:
                            break
                    keys[i], cells[i] = fv, v
    return size, bound, expanded, True


@njit(cache=True)
def _first_search(cost, g, rhs, heap, goal, start, km, h, w):
    """The first search from scratch, as a plain backward A* (one key, no stale-key tests).

    It leaves exactly the state D* Lite's own first search would: every expanded cell
    consistent (g = rhs, exact), every cell it reached but did not expand with its best
    rhs so far and g = inf, in the D* Lite queue with its key — so repairs carry on from
    it. It expands every cell whose f is at most the start's (D* Lite expands those with
    a smaller key), so a repair right after has none of them left to do. On a fresh grid,
    where every step is an expansion, this is about twice as fast as the general loop.
    """
    sx = start % w
    sy = start // w
    keys = np.empty(4096, np.float64)
    cells = np.empty(4096, np.int64)
    keys[0] = _octile(goal % w, goal // w, sx, sy)
    cells[0] = goal
    size, bound, expanded, done = 1, INF, 0, False
    while not done:
        size, bound, steps, done = _first_search_steps(cost, g, rhs, keys, cells, size, bound, goal, sx, sy, h, w)
        expanded += steps
        if not done:
            grown_keys = np.empty(2 * len(keys), np.float64)
            grown_cells = np.empty(2 * len(cells), np.int64)
            grown_keys[:size] = keys[:size]
            grown_cells[:size] = cells[:size]
            keys, cells = grown_keys, grown_cells
    # Every inconsistent cell -- the frontier -- goes to the D* Lite queue, once, with its
    # D* Lite key. A scan of the grid, a millisecond a million cells, next to the search's tens.
    heap[3][0] = 0
    for u in range(len(g)):
        if g[u] != rhs[u]:
            a, b = _key(g, rhs, u, sx, sy, km, w)
            _hpush(heap, a, b, u, g, rhs, sx, sy, km, w)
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
        self.searched = False  # no search yet: the first one is a plain A* (_first_search)

    def _index(self, cell: tuple[int, int]) -> int:
        x, y = cell
        if not (0 <= x < self.w and 0 <= y < self.h):
            raise ValueError(f"cell {cell} is outside the {self.w}x{self.h} grid")
        return y * self.w + x

    def plan(self, limit: int = 1 << 62) -> np.ndarray:
        """Repair the search and return the path as an N×2 array of (x, y) cells; empty if none.
        ``limit`` bounds a repair's expansions (the first search is not bounded)."""
        if not self.searched:
            self.searched = True
            self.expanded = _first_search(self.cost, self.g, self.rhs, self.heap, self.goal, self.start, self.km,
                                          self.h, self.w)
        else:
            self.expanded = _compute(self.cost, self.g, self.rhs, self.heap, self.goal, self.start, self.km,
                                     self.h, self.w, limit)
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
