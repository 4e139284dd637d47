"""Planning-host figures, side by side with a compiled A* peer where one exists.

- ``planner.full_ms``: a full D* Lite plan on a 1000 × 1000 grid with 400
  circular obstacles, against ``pyastar2d`` (C++ A*) on the same grid and
  endpoints (``planner.full_ratio``).
- ``planner.replan_ms``: repairing that plan after 196 cells near the robot
  become blocked and the robot has moved (``planner.replan_ratio`` to a full plan).
- ``arbiter.cycle_ms``: every controller and veto of the ``feedback`` mode on
  about 700 obstacle points.
- ``mapper.integrate_ms``: one eye cycle's terrain and traversability patch
  into the 200 m map, with the changed cells handed to the planner.
"""

from __future__ import annotations

import statistics
import time

import cv2
import numpy as np
import pyastar2d

from bench.figures import Figure, median_ms
from planner_host.arbiter import Arbiter
from planner_host.controllers import Context
from planner_host.dstar import DStarLite
from planner_host.gridmap import GridSpec
from planner_host.mapper import Mapper
from planner_host.modes import mode
from planner_host.planner import GridPlanner


def _grid(n: int = 1000, seed: int = 0) -> tuple[np.ndarray, tuple[int, int], tuple[int, int]]:
    rng = np.random.default_rng(seed)
    occupied = np.zeros((n, n), np.uint8)
    for _ in range(400):
        cv2.circle(occupied, (int(rng.integers(0, n)), int(rng.integers(0, n))), int(rng.integers(5, 25)), 1, -1)
    start, goal = (20, 20), (n - 20, n - 20)
    for x, y in (start, goal):
        occupied[y - 30:y + 30, x - 30:x + 30] = 0
    return np.where(occupied > 0, np.inf, 1.0), start, goal


def _full_and_replan(repeat: int) -> tuple[list[float], list[float], list[float]]:
    cost, start, goal = _grid()
    weights = cost.astype(np.float32)
    warm = DStarLite(np.ones((20, 20)), (19, 19), (0, 0))  # compile before timing
    warm.plan()
    warm.set_costs(np.array([[5, 5]]), np.array([np.inf]))
    warm.move_start((1, 1))
    warm.plan()
    full, replan, peer = [], [], []
    for _ in range(repeat):
        planner = DStarLite(cost, goal, start)
        t0 = time.perf_counter()
        path = planner.plan()
        full.append((time.perf_counter() - t0) * 1e3)
        x, y = path[15]
        cells = np.array([[x + dx, y + dy] for dx in range(-7, 7) for dy in range(-7, 7)])
        t0 = time.perf_counter()
        planner.set_costs(cells, np.full(len(cells), np.inf))
        planner.move_start(tuple(int(v) for v in path[3]))
        planner.plan()
        replan.append((time.perf_counter() - t0) * 1e3)
        t0 = time.perf_counter()
        pyastar2d.astar_path(weights, (start[1], start[0]), (goal[1], goal[0]), allow_diagonal=True)
        peer.append((time.perf_counter() - t0) * 1e3)
    return full, replan, peer


def _arbiter_ms(repeat: int) -> float:
    rng = np.random.default_rng(1)
    stereo = rng.uniform(-4, 4, (500, 2))
    colour = rng.uniform(-4, 4, (200, 2))
    arbiter = Arbiter(mode("feedback").build_controllers())
    context = Context((0.0, 0.0, 0.0), stereo, colour, 0.3, 0.2)
    return median_ms(lambda: arbiter.decide(context), repeat)


def _mapper_ms(repeat: int) -> float:
    from eye.geometry import pose_transform
    from eye.processor import Calibration, EyeProcessor
    from sim_bridge.cameras import CameraRig
    from sim_bridge.render import Scene
    from sim_bridge.world import load_world

    rig = CameraRig()
    k = rig.intrinsics
    left, right = rig.render_pair(Scene(load_world("cul_de_sac"), 0), (0.0, 0.0, 0.0), "left")
    cal = Calibration(k.width, k.height, k.fx, k.cx, k.cy, rig.params.baseline_m,
                      pose_transform(rig.left_in_base("left")))
    result = EyeProcessor().process(left.rgb, right.rgb, cal, (0.0, 0.0, 0.0))
    t, c = result.terrain, result.traversability
    grid = GridSpec.centred(200.0)
    samples = []
    planner = GridPlanner(grid, Mapper(grid).cost)  # built once: a 2000 x 2000 grid takes a while
    for _ in range(repeat):
        mapper = Mapper(grid)
        planner.map_cost = mapper.cost
        start = time.perf_counter()
        planner.update(*mapper.add_terrain(t.x, t.y, t.kind, t.height, t.confidence))
        planner.update(*mapper.add_colour(c.x, c.y, c.cost, c.confidence))
        samples.append((time.perf_counter() - start) * 1e3)
    return statistics.median(samples[1:])


def run(quick: bool = False) -> list[Figure]:
    full, replan, peer = _full_and_replan(3 if quick else 9)
    full_ms, replan_ms, peer_ms = statistics.median(full), statistics.median(replan), statistics.median(peer)
    return [
        Figure("planner.full_ms", full_ms, "ms", peer="pyastar2d", peer_value=peer_ms,
               note="1000x1000 grid, 400 obstacles, corner to corner; ratio = ours / compiled A*"),
        Figure("planner.full_ratio", full_ms / peer_ms, "x", "<= 2"),
        Figure("planner.replan_ms", replan_ms, "ms", note="196 cells blocked near the robot, robot moved 3 cells"),
        Figure("planner.replan_ratio", replan_ms / full_ms, "x", "<= 0.1"),
        Figure("arbiter.cycle_ms", _arbiter_ms(50 if quick else 300), "ms", "<= 5",
               note="feedback mode: follow-plan, avoid and veto on 500 stereo + 200 colour points"),
        Figure("mapper.integrate_ms", _mapper_ms(5 if quick else 20), "ms", "<= 5",
               note="one eye cycle (terrain + traversability patch) into the 200 m map, with planner update"),
    ]
