"""Small test worlds: the common header of a world file around a few obstacles."""

from __future__ import annotations


def world_yaml(name: str, obstacles: list[str], half_size: float = 20.0, goal: tuple[float, float] = (10.0, 0.0),
               zones: list[str] | None = None) -> str:
    """A world file: start at the origin facing east, square bounds, the given obstacle lines."""
    lines = [
        f"name: {name}",
        "gps_origin: {lat: 33.7756, lon: -84.3963}",
        f"bounds: {{xmin: {-half_size}, ymin: {-half_size}, xmax: {half_size}, ymax: {half_size}}}",
        "start: {x: 0.0, y: 0.0, yaw: 0.0}",
        f"goal: {{x: {goal[0]}, y: {goal[1]}}}",
        "obstacles:" + ("" if obstacles else " []"),
        *(f"  - {o}" for o in obstacles),
    ]
    if zones:
        lines += ["zones:", *(f"  - {z}" for z in zones)]
    return "\n".join(lines) + "\n"
