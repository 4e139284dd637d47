"""World files: YAML descriptions of an outdoor test site, loaded and checked.

The format is the one docs/simulator.md describes ("World files"): metres in the ``map``
frame, yaw in radians. A world is named (a file shipped in
``sim_bridge/worlds/``) or given by path. Every mistake is one
:class:`WorldError` naming the file and the field, e.g.
``my.yaml: obstacles[3].radius: must be a number, got 'big'``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lagr.hosting.yaml_fields import FieldReader, parse_yaml, resolve_shipped, shipped_names
from lagr.vehicle.vehicle_profile import VehicleProfile, load_vehicle

OBSTACLE_KINDS = ("tree", "log", "rock", "bush")
ZONE_KINDS = ("grass", "dirt", "mud")
TOP_LEVEL = {"name", "gps_origin", "bounds", "start", "goal", "obstacles", "zones", "description"}
DEFAULT_LOG_RADIUS = 0.2


class WorldError(ValueError):
    """A world file that cannot be used; the message names file and field."""


@dataclass(frozen=True)
class Round:
    """A tree or a bush: a vertical cylinder (``kind`` says which, for its colour and label)."""

    x: float
    y: float
    radius: float
    height: float
    kind: str = "tree"


@dataclass(frozen=True)
class Log:
    start: tuple[float, float]
    end: tuple[float, float]
    radius: float
    kind: str = "log"

    @property
    def height(self) -> float:
        return 2.0 * self.radius


@dataclass(frozen=True)
class Rock:
    polygon: tuple[tuple[float, float], ...]
    height: float
    kind: str = "rock"


Obstacle = Round | Log | Rock


@dataclass(frozen=True)
class Zone:
    kind: str
    polygon: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Bounds:
    xmin: float
    ymin: float
    xmax: float
    ymax: float

    def contains(self, x: float, y: float) -> bool:
        return self.xmin <= x <= self.xmax and self.ymin <= y <= self.ymax


@dataclass(frozen=True)
class World:
    name: str
    gps_origin: tuple[float, float]  # lat, lon (degrees)
    bounds: Bounds
    start: tuple[float, float, float]  # x, y, yaw
    goal: tuple[float, float]
    obstacles: tuple[Obstacle, ...]
    zones: tuple[Zone, ...] = ()
    source: str = ""
    description: str = ""
    extra: dict = field(default_factory=dict, compare=False)

    def distance_to_obstacles(self, x: float, y: float) -> float:
        """Distance from a point to the nearest obstacle surface (negative inside)."""
        if not self.obstacles:
            return math.inf
        return min(obstacle_distance(o, x, y) for o in self.obstacles)

    def zone_at(self, x: float, y: float) -> str:
        """Ground kind at a point: the last zone containing it, else grass."""
        kind = "grass"
        for zone in self.zones:
            if point_in_polygon(x, y, zone.polygon):
                kind = zone.kind
        return kind


# --- geometry ----------------------------------------------------------------


def point_in_polygon(x: float, y: float, polygon) -> bool:
    inside = False
    n = len(polygon)
    for i in range(n):
        x1, y1 = polygon[i]
        x2, y2 = polygon[(i + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def _segment_distance(px: float, py: float, a, b) -> float:
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / length2))
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


def obstacle_distance(obstacle: Obstacle, x: float, y: float) -> float:
    """Signed distance from (x, y) to an obstacle's footprint (negative inside)."""
    if isinstance(obstacle, Round):
        return math.hypot(x - obstacle.x, y - obstacle.y) - obstacle.radius
    if isinstance(obstacle, Log):
        return _segment_distance(x, y, obstacle.start, obstacle.end) - obstacle.radius
    poly = obstacle.polygon
    edge = min(_segment_distance(x, y, poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly)))
    return -edge if point_in_polygon(x, y, poly) else edge


def footprint_clearance(world: World, x: float, y: float, yaw: float, vehicle: VehicleProfile | None = None) -> float:
    """Smallest distance from the robot body's outline (the default vehicle's unless given) to any obstacle."""
    corners = (vehicle or load_vehicle()).footprint_in_map(x, y, yaw)
    samples = []
    for i in range(4):
        a, b = corners[i], corners[(i + 1) % 4]
        for t in np.linspace(0.0, 1.0, 10, endpoint=False):
            samples.append(a + t * (b - a))
    samples.append(np.array([x, y]))
    return min(world.distance_to_obstacles(float(px), float(py)) for px, py in samples)


# --- loading -----------------------------------------------------------------


def shipped_worlds() -> list[str]:
    return shipped_names("sim_bridge", "worlds")


def resolve_world_path(name_or_path: str) -> Path:
    return resolve_shipped(name_or_path, "sim_bridge", "worlds", "world", WorldError)


def load_world(name_or_path: str, vehicle: VehicleProfile | None = None) -> World:
    """Load a world by shipped name or by path; raise WorldError on any mistake (a start that puts
    ``vehicle``'s body, the default vehicle's unless given, inside an obstacle among them)."""
    path = resolve_world_path(name_or_path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise WorldError(f"{path}: cannot read world file: {exc.strerror}") from None
    return parse_world(text, str(path), vehicle)


def parse_world(text: str, source: str = "<world>", vehicle: VehicleProfile | None = None) -> World:
    return _Parser(source, vehicle).world(parse_yaml(text, source, WorldError))


class _Parser(FieldReader):
    def __init__(self, source: str, vehicle: VehicleProfile | None = None) -> None:
        super().__init__(source, WorldError)
        self.vehicle = vehicle

    def polygon(self, parent: dict, where: str) -> tuple[tuple[float, float], ...]:
        if "polygon" not in parent:
            self.fail(f"{where}.polygon", "missing")
        value = parent["polygon"]
        if not isinstance(value, list) or len(value) < 3:
            self.fail(f"{where}.polygon", "must be a list of at least 3 points")
        return tuple(self.point(p, f"{where}.polygon[{i}]") for i, p in enumerate(value))

    def obstacle(self, item: Any, where: str) -> Obstacle:
        item = self.mapping(item, where)
        kind = item.get("kind")
        if kind is None:
            self.fail(f"{where}.kind", "missing")
        if kind not in OBSTACLE_KINDS:
            self.fail(f"{where}.kind", f"unknown kind {kind!r} (expected one of {', '.join(OBSTACLE_KINDS)})")
        if kind in ("tree", "bush"):
            self.only(item, {"kind", "x", "y", "radius", "height"}, where)
            return Round(
                self.number(item, "x", where),
                self.number(item, "y", where),
                self.number(item, "radius", where, positive=True),
                self.number(item, "height", where, positive=True),
                kind,
            )
        if kind == "log":
            self.only(item, {"kind", "from", "to", "radius"}, where)
            for key in ("from", "to"):
                if key not in item:
                    self.fail(f"{where}.{key}", "missing")
            return Log(
                self.point(item["from"], f"{where}.from"),
                self.point(item["to"], f"{where}.to"),
                self.number(item, "radius", where, default=DEFAULT_LOG_RADIUS, positive=True),
            )
        self.only(item, {"kind", "polygon", "height"}, where)
        return Rock(self.polygon(item, where), self.number(item, "height", where, positive=True))

    def zone(self, item: Any, where: str) -> Zone:
        item = self.mapping(item, where)
        self.only(item, {"kind", "polygon"}, where)
        kind = item.get("kind")
        if kind not in ZONE_KINDS:
            self.fail(f"{where}.kind", f"unknown zone kind {kind!r} (expected one of {', '.join(ZONE_KINDS)})")
        return Zone(kind, self.polygon(item, where))

    def world(self, data: Any) -> World:
        if data is None:
            self.fail("(top level)", "the file is empty")
        data = self.mapping(data, "(top level)")
        unknown = sorted(set(data) - TOP_LEVEL)
        if unknown:
            self.fail(str(unknown[0]), f"unknown field (allowed: {', '.join(sorted(TOP_LEVEL))})")
        name = data.get("name")
        if not isinstance(name, str) or not name:
            self.fail("name", "missing" if name is None else f"must be a string, got {name!r}")
        origin = self.mapping(data.get("gps_origin", None) or self.fail("gps_origin", "missing"), "gps_origin")
        lat = self.number(origin, "lat", "gps_origin")
        lon = self.number(origin, "lon", "gps_origin")
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            self.fail("gps_origin", f"lat/lon out of range: {lat}, {lon}")
        b = self.mapping(data.get("bounds") or self.fail("bounds", "missing"), "bounds")
        bounds = Bounds(*(self.number(b, k, "bounds") for k in ("xmin", "ymin", "xmax", "ymax")))
        if bounds.xmin >= bounds.xmax or bounds.ymin >= bounds.ymax:
            self.fail("bounds", "xmin/ymin must be below xmax/ymax")
        s = self.mapping(data.get("start") or self.fail("start", "missing"), "start")
        start = (self.number(s, "x", "start"), self.number(s, "y", "start"), self.number(s, "yaw", "start", 0.0))
        g = self.mapping(data.get("goal") or self.fail("goal", "missing"), "goal")
        goal = (self.number(g, "x", "goal"), self.number(g, "y", "goal"))
        raw_obstacles = data.get("obstacles", [])
        if not isinstance(raw_obstacles, list):
            self.fail("obstacles", "must be a list")
        obstacles = tuple(self.obstacle(item, f"obstacles[{i}]") for i, item in enumerate(raw_obstacles))
        raw_zones = data.get("zones", []) or []
        if not isinstance(raw_zones, list):
            self.fail("zones", "must be a list")
        zones = tuple(self.zone(item, f"zones[{i}]") for i, item in enumerate(raw_zones))
        world = World(name, (lat, lon), bounds, start, goal, obstacles, zones, self.source,
                      str(data.get("description", "")))
        if not bounds.contains(*start[:2]):
            self.fail("start", f"({start[0]}, {start[1]}) is outside the bounds")
        if not bounds.contains(*goal):
            self.fail("goal", f"({goal[0]}, {goal[1]}) is outside the bounds")
        for i, obstacle in enumerate(obstacles):
            if obstacle_distance(obstacle, goal[0], goal[1]) < 0:
                self.fail("goal", f"is inside obstacles[{i}] ({obstacle.kind})")
        clearance = footprint_clearance(world, *start, self.vehicle)
        if clearance < 0:
            hit = min(range(len(obstacles)), key=lambda i: obstacle_distance(obstacles[i], start[0], start[1]))
            self.fail("start", f"the robot at ({start[0]}, {start[1]}) would be inside obstacles[{hit}] "
                               f"({obstacles[hit].kind})")
        return world
