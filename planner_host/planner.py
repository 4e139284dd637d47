"""The planner: D* Lite over the mapper's combined cost, with a circular footprint.

The paper's planner is *optimistic*: it sees the robot as a circle with the
drive-wheel width as diameter, so lethal cells are grown by 0.30 m. The
*pessimistic* baseline grows them by the circle that circumscribes the
body about the turning axis (0.81 m) — the choice the paper argues against.
Unknown cells are free; colour costs make a cell dearer, not impassable.
Cells within half a metre beyond the inflation are dearer the nearer they
are (up to 3 times): where there is room the plan keeps its distance from
obstacles instead of grazing them at exactly the circle's radius, which the
long real body, turning about its front axle, cannot do round a corner; a
narrow gap stays passable, only dearer.
Changed cells from the mapper are re-inflated in a window around them and
only the planner costs that really changed are handed to D* Lite, which
repairs its search; the robot's motion moves the search's start.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from lagr.vehicle.vehicle_profile import load_vehicle
from planner_host.dstar import DStarLite
from planner_host.gridmap import GridSpec
from planner_host.mapper import LETHAL, UNKNOWN


def circle_kernel(radius_cells: float) -> np.ndarray:
    """Offsets whose centres lie strictly within ``radius_cells``: the lethal cells a circle reaches.

    A circle whose centre is exactly its radius from an obstacle cell's centre touches it
    and no more: with the cell's obstacle placed at its centre (unbiased, to half a cell),
    that pose is free. Counting the touch as a hit closed a gap exactly one circle plus
    two cells wide (the cul-de-sac's 0.80 m opening, its log tips on cell edges) to the
    0.60 m circle, which a real 0.60 m body fits through.
    """
    r = int(math.ceil(radius_cells - 1e-9))
    dy, dx = np.mgrid[-r:r + 1, -r:r + 1]
    return ((dx * dx + dy * dy) < radius_cells * radius_cells - 1e-6).astype(np.uint8)


class GridPlanner:
    def __init__(self, grid: GridSpec, map_cost: np.ndarray, inflation_m: float | None = None,
                 soft_weight: float = 3.0, clearance_m: float = 0.5, clearance_weight: float = 2.0,
                 area: tuple[float, float, float, float] | None = None, standing_m: float | None = None) -> None:
        """``inflation_m``: the radius lethal cells grow by; ``standing_m``: the disk round the robot
        that stays drivable whatever the map says. Both default to the default vehicle's optimistic circle."""
        optimistic = load_vehicle().optimistic_radius_m
        inflation_m = optimistic if inflation_m is None else inflation_m
        self.standing_m = optimistic if standing_m is None else standing_m
        self.grid = grid
        self.map_cost = map_cost  # the mapper's combined cost, shared (read only here)
        self.inflation_m = inflation_m
        self.soft_weight = soft_weight
        self.clearance_weight = clearance_weight
        r = int(math.floor(inflation_m / grid.resolution + 1e-9))
        self._kernel = circle_kernel(inflation_m / grid.resolution)
        self._r = r
        self._clearance = int(round(clearance_m / grid.resolution))  # cells of dearer ground beyond r
        self._reach = r + self._clearance  # how far a lethal cell changes planner costs
        # The operating area (xmin, ymin, xmax, ymax): no plan leaves it, as a course's fence or
        # a survey boundary; None plans anywhere on the map.
        self._area = None
        if area is not None:
            ix0, iy0 = grid.index(area[0], area[1])
            ix1, iy1 = grid.index(area[2], area[3])
            self._area = (int(ix0), int(iy0), int(ix1), int(iy1))
        self.cost = self._planner_cost(map_cost, 0, 0)
        self.dstar: DStarLite | None = None
        self.goal: tuple[int, int] | None = None
        self.last_path: np.ndarray | None = None
        self.fresh_searches = 0

    def _planner_cost(self, window: np.ndarray, x0: int, y0: int) -> np.ndarray:
        """Planner costs of a window of the map whose first cell is (x0, y0)."""
        lethal = (window == LETHAL).astype(np.uint8)
        blocked = cv2.dilate(lethal, self._kernel) > 0 if self._r > 0 else lethal > 0
        soft = np.where(window == UNKNOWN, 0, np.minimum(window, 253)).astype(np.float64)
        cost = 1.0 + self.soft_weight * soft / 253.0
        if self._clearance > 0 and self.clearance_weight > 0 and lethal.any():
            # distance (cells) to the nearest lethal cell: 1 - lethal is zero there
            distance = cv2.distanceTransform(1 - lethal, cv2.DIST_L2, 5)
            near = np.clip((self._reach - distance) / self._clearance, 0.0, 1.0)
            cost += self.clearance_weight * near
        cost[blocked] = np.inf
        if self._area is not None:
            ix0, iy0, ix1, iy1 = self._area
            cols = np.arange(x0, x0 + window.shape[1])
            rows = np.arange(y0, y0 + window.shape[0])
            cost[(rows < iy0) | (rows > iy1), :] = np.inf
            cost[:, (cols < ix0) | (cols > ix1)] = np.inf
        return cost

    def set_goal(self, x: float, y: float, robot_xy: tuple[float, float]) -> None:
        gx, gy = self.grid.index(x, y)
        sx, sy = self.grid.index(*robot_xy)
        if not (self.grid.inside(gx, gy) and self.grid.inside(sx, sy)):
            raise ValueError(f"goal ({x:.1f}, {y:.1f}) or robot ({robot_xy[0]:.1f}, {robot_xy[1]:.1f}) is outside "
                             f"the {self.grid.size_m:g} m map")
        self.goal = (int(gx), int(gy))
        cost = self.cost.copy()
        cost[self.goal[1], self.goal[0]] = max(1.0, cost[self.goal[1], self.goal[0]]) if math.isfinite(
            cost[self.goal[1], self.goal[0]]) else 1.0
        self.dstar = DStarLite(cost, self.goal, (int(sx), int(sy)))

    def update(self, ix: np.ndarray, iy: np.ndarray) -> int:
        """The mapper changed these cells; repair the planner costs around them. Returns cells changed."""
        if len(ix) == 0:
            return 0
        n, r = self.grid.cells, self._reach + 1
        x0, x1 = max(0, int(ix.min()) - r), min(n, int(ix.max()) + r + 1)
        y0, y1 = max(0, int(iy.min()) - r), min(n, int(iy.max()) + r + 1)
        # inflate with a margin so cells at the window's edge see lethal cells just outside it
        ex0, ex1, ey0, ey1 = max(0, x0 - r), min(n, x1 + r), max(0, y0 - r), min(n, y1 + r)
        fresh = self._planner_cost(self.map_cost[ey0:ey1, ex0:ex1], ex0, ey0)[y0 - ey0:y1 - ey0, x0 - ex0:x1 - ex0]
        old = self.cost[y0:y1, x0:x1]
        diff = ~((fresh == old) | (np.isinf(fresh) & np.isinf(old)))
        dy, dx = np.nonzero(diff)
        if len(dx) == 0:
            return 0
        self.cost[y0:y1, x0:x1] = fresh
        if self.dstar is not None:
            cells = np.stack([dx + x0, dy + y0], -1)
            values = fresh[dy, dx].copy()
            at_goal = (cells[:, 0] == self.goal[0]) & (cells[:, 1] == self.goal[1])
            values[at_goal & np.isinf(values)] = 1.0  # the goal itself stays reachable
            self.dstar.set_costs(cells, values)
        return len(dx)

    def plan(self, robot_xy: tuple[float, float]) -> np.ndarray | None:
        """The path from the robot to the goal in map coordinates (N×2), or None if there is none."""
        if self.dstar is None:
            return None
        sx, sy = self.grid.index(*robot_xy)
        if not self.grid.inside(sx, sy):
            return None
        start = (int(sx), int(sy))
        # Where the robot stands is drivable, whatever the map says (a hazard it just reported,
        # an obstacle it brushes): cells it covers may be left, at a price, so it can plan away.
        cx, cy = self.grid.disk(*robot_xy, self.standing_m)
        under = np.isinf(self.dstar.cost[cy, cx])
        if under.any():
            self.dstar.set_costs(np.stack([cx[under], cy[under]], -1), np.full(int(under.sum()), 20.0))
        self.dstar.move_start(start)
        cells = self.dstar.plan()
        if len(cells) == 0:
            # Before saying there is no way, search once from scratch: a robot that wrongly
            # believes it is walled in stops for good, and a fresh search is cheap next to that.
            self.fresh_searches += 1
            self.dstar = DStarLite(self.dstar.cost, self.goal, start)
            cells = self.dstar.plan()
        if len(cells) == 0:
            self.last_path = None
            return None
        x, y = self.grid.centre(cells[:, 0], cells[:, 1])
        self.last_path = np.stack([x, y], -1)
        return self.last_path
