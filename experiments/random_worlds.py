"""Random cul-de-sacs: a U of logs and trees whose closed end has one opening
too narrow for the real body (but wide enough for the optimistic planner),
with the goal beyond it. Seeded; size, which wall holds the opening, kind of
obstacles and the gap geometry vary. Written as ordinary world YAML."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml


def random_cul_de_sac(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    depth = float(rng.uniform(5.0, 8.0))  # start to closed end
    half_width = float(rng.uniform(2.5, 4.0))
    back = float(rng.uniform(2.5, 4.0))  # how far the walls reach behind the start (the open side)
    gap = float(rng.uniform(0.68, 0.80))  # < 0.9 m (body + margin), >= 0.6 m (the planner's circle)
    gap_centre = float(rng.uniform(-half_width + 1.2, half_width - 1.2))
    kind = str(rng.choice(["log", "trees", "mixed"]))
    obstacles: list[dict] = []

    def wall(a, b):
        (x0, y0), (x1, y1) = a, b
        length = math.hypot(x1 - x0, y1 - y0)
        if kind == "log" or (kind == "mixed" and rng.random() < 0.5):
            obstacles.append({"kind": "log", "from": [round(x0, 2), round(y0, 2)],
                              "to": [round(x1, 2), round(y1, 2)], "radius": 0.2})
        else:  # a row of trees with gaps far too narrow to pass
            n = max(2, int(length / 0.55) + 1)
            for t in np.linspace(0, 1, n):
                obstacles.append({"kind": "tree", "x": round(float(x0 + t * (x1 - x0)), 2),
                                  "y": round(float(y0 + t * (y1 - y0)), 2),
                                  "radius": 0.22, "height": round(float(rng.uniform(3, 5)), 1)})

    wall((-back, half_width), (depth, half_width))
    wall((-back, -half_width), (depth, -half_width))
    # the closed end, with the opening's edges 0.2 m (log radius) inside the gap's bounds
    wall((depth, half_width), (depth, gap_centre + gap / 2 + 0.2))
    wall((depth, gap_centre - gap / 2 - 0.2), (depth, -half_width))
    goal_x = depth + float(rng.uniform(6.0, 10.0))
    return {
        "name": f"random_cul_de_sac_{seed}",
        "description": f"random cul-de-sac (seed {seed}): {kind} walls, a {gap:.2f} m opening at y={gap_centre:.2f}",
        "gps_origin": {"lat": 33.7756, "lon": -84.3963},
        "bounds": {"xmin": round(-back - 6, 1), "ymin": round(-half_width - 6, 1), "xmax": round(goal_x + 4, 1),
                   "ymax": round(half_width + 6, 1)},
        "start": {"x": 0.0, "y": 0.0, "yaw": 0.0},
        "goal": {"x": round(goal_x, 2), "y": 0.0},
        "obstacles": obstacles,
    }


def write_random_worlds(out: Path, seeds: list[int]) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for seed in seeds:
        path = out / f"random_cul_de_sac_{seed}.yaml"
        path.write_text(yaml.safe_dump(random_cul_de_sac(seed), sort_keys=False))
        paths.append(path)
    return paths
