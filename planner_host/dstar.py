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

import heapq
import math

import numba
import numpy as np
from numba import njit
from numba.typed import List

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


@njit(cache=True)
def _key(g, rhs, idx, sx, sy, km, w):
    m = min(g[idx], rhs[idx])
    x = idx % w
    y = idx // w
    return (m + _octile(x, y, sx, sy) + km, m)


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
        heapq.heappush(heap, (k1, k2, idx))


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
def _compute(cost, g, rhs, heap, goal, start, km, h, w, limit):
    sx = start % w
    sy = start // w
    expanded = 0
    while len(heap) > 0:
        top = heap[0]
        ks = _key(g, rhs, start, sx, sy, km, w)
        if not ((top[0], top[1]) < ks or rhs[start] > g[start]):
            break
        k1, k2, u = heapq.heappop(heap)
        if g[u] == rhs[u]:
            continue  # consistent: a stale entry
        knew = _key(g, rhs, u, sx, sy, km, w)
        if (k1, k2) < knew:
            heapq.heappush(heap, (knew[0], knew[1], u))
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
                            heapq.heappush(heap, (kk[0], kk[1], v))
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
def _extract(cost, g, start, goal, h, w, max_len):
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
                if c + g[v] < best:
                    best = c + g[v]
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
    heapq.heappush(heap, (k1, k2, idx))


def _new_heap():
    heap = List()
    heap.append((0.0, 0.0, numba.int64(0)))
    heap.pop()
    return heap


class DStarLite:
    """Incremental shortest paths to one goal on a cost grid (see module docstring)."""

    def __init__(self, cost: np.ndarray, goal: tuple[int, int], start: tuple[int, int]) -> None:
        self.cost = np.ascontiguousarray(cost, dtype=np.float64)
        self.h, self.w = self.cost.shape
        self.goal = self._index(goal)
        self.start = self._index(start)
        self.last_start = self.start
        self.km = 0.0
        n = self.h * self.w
        self.g = np.full(n, INF)
        self.rhs = np.full(n, INF)
        self.rhs[self.goal] = 0.0
        self.heap = _new_heap()
        gx, gy = goal
        sx, sy = start
        k = _octile(gx, gy, sx, sy)
        _push(self.heap, float(k), 0.0, numba.int64(self.goal))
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
        idx = _extract(self.cost, self.g, self.start, self.goal, self.h, self.w, 4 * (self.h + self.w) + self.h
                       * self.w // 8 + 16)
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
        for (x, y), value in zip(np.asarray(cells, dtype=np.int64), np.asarray(values, dtype=np.float64),
                                 strict=True):
            if self.cost[y, x] == value:
                continue
            self.cost[y, x] = value
            _update_around(self.cost, self.g, self.rhs, self.heap, int(y * self.w + x), self.goal, sx, sy, self.km,
                           self.h, self.w)
