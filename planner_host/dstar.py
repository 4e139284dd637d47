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
from numba import float64, int64, njit
from numba.experimental import jitclass

INF = np.inf
SQRT2 = math.sqrt(2.0)
_DX = np.array([1, -1, 0, 0, 1, 1, -1, -1], dtype=np.int64)
_DY = np.array([0, 0, 1, -1, 1, -1, 1, -1], dtype=np.int64)
_STEP = np.array([1.0, 1.0, 1.0, 1.0, SQRT2, SQRT2, SQRT2, SQRT2])


@jitclass([("k1", float64[:]), ("k2", float64[:]), ("idx", int64[:]), ("size", int64)])
class _Heap:
    """Binary min-heap of (k1, k2, cell) on growable arrays (entries go stale, never removed)."""

    def __init__(self, capacity):
        self.k1 = np.empty(capacity, np.float64)
        self.k2 = np.empty(capacity, np.float64)
        self.idx = np.empty(capacity, np.int64)
        self.size = 0

    def _less(self, a, b):
        return self.k1[a] < self.k1[b] or (self.k1[a] == self.k1[b] and self.k2[a] < self.k2[b])

    def _swap(self, a, b):
        self.k1[a], self.k1[b] = self.k1[b], self.k1[a]
        self.k2[a], self.k2[b] = self.k2[b], self.k2[a]
        self.idx[a], self.idx[b] = self.idx[b], self.idx[a]

    def push(self, k1, k2, idx):
        if self.size == len(self.k1):
            grown = 2 * len(self.k1)
            for name in range(3):
                if name == 0:
                    new = np.empty(grown, np.float64)
                    new[: self.size] = self.k1[: self.size]
                    self.k1 = new
                elif name == 1:
                    new = np.empty(grown, np.float64)
                    new[: self.size] = self.k2[: self.size]
                    self.k2 = new
                else:
                    newi = np.empty(grown, np.int64)
                    newi[: self.size] = self.idx[: self.size]
                    self.idx = newi
        i = self.size
        self.k1[i], self.k2[i], self.idx[i] = k1, k2, idx
        self.size += 1
        while i > 0:
            parent = (i - 1) // 2
            if self._less(i, parent):
                self._swap(i, parent)
                i = parent
            else:
                break

    def pop(self):
        k1, k2, idx = self.k1[0], self.k2[0], self.idx[0]
        self.size -= 1
        last = self.size
        if last > 0:
            self.k1[0], self.k2[0], self.idx[0] = self.k1[last], self.k2[last], self.idx[last]
            i = 0
            while True:
                left = 2 * i + 1
                if left >= last:
                    break
                child = left
                if left + 1 < last and self._less(left + 1, left):
                    child = left + 1
                if self._less(child, i):
                    self._swap(child, i)
                    i = child
                else:
                    break
        return k1, k2, idx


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
        heap.push(k1, k2, idx)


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
    while heap.size > 0:
        ks = _key(g, rhs, start, sx, sy, km, w)
        if not ((heap.k1[0], heap.k2[0]) <= ks or rhs[start] != g[start]):
            break
        k1, k2, u = heap.pop()
        if g[u] == rhs[u]:
            continue  # consistent: a stale entry
        knew = _key(g, rhs, u, sx, sy, km, w)
        if (k1, k2) < knew:
            heap.push(knew[0], knew[1], u)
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
                            heap.push(kk[0], kk[1], v)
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


@njit(cache=True)
def _push(heap, k1, k2, idx):
    heap.push(k1, k2, idx)


class DStarLite:
    """Incremental shortest paths to one goal on a cost grid (see module docstring)."""

    def __init__(self, cost: np.ndarray, goal: tuple[int, int], start: tuple[int, int]) -> None:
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
        self.heap = _Heap(max(1024, n // 8))
        gx, gy = goal
        sx, sy = start
        k1, k2 = _key(self.g, self.rhs, self.goal, sx, sy, 0.0, self.w)
        self.heap.push(k1, k2, self.goal)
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
