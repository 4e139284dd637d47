"""DAMN-style voting and veto controllers (paper §III-D).

The actions are 72 straight lines at 5° over (−π, π], robot-centred (0 =
ahead, positive = left). A controller (the :class:`Controller` protocol)
returns an :class:`Opinion`: a vote per action and a veto mask. The veto
controllers know the real robot: an action is "turn in place about the
turning axis to that direction, then drive 1 m", and it is vetoed when the
pessimistic footprint (the body plus a safety margin) would touch an
obstacle during the rotation or the translation. Those that guard the body
this way also answer the arbiter's questions of the :class:`BodyGuard`
protocol (is a turn in place safe, is backing out safe, is an obstacle near).

:data:`CONTROLLERS` names every controller; its parameters, with their
defaults, are its constructor's keyword arguments (``parameters(name)``),
which a ``--controllers`` file may set.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from lagr.vehicle.vehicle_profile import VehicleProfile, load_vehicle

ACTIONS = np.deg2rad(np.arange(-175.0, 180.1, 5.0))  # 72 actions, (-pi, pi]
SWEEP_STEP = np.deg2rad(2.5)
_SWEEP = np.arange(-math.pi, math.pi + 1e-9, SWEEP_STEP)  # the turns a rotation check looks at
_SWEEP_COS, _SWEEP_SIN = np.cos(_SWEEP)[:, None], np.sin(_SWEEP)[:, None]
# each action's turn, from 0 to the action, as a span of sweep indices
_ACTION_IN_SWEEP = np.array([int(np.argmin(np.abs(_SWEEP - angle))) for angle in ACTIONS])
_SWEEP_ZERO = int(np.argmin(np.abs(_SWEEP)))
_ROTATION_LO, _ROTATION_HI = np.minimum(_SWEEP_ZERO, _ACTION_IN_SWEEP), np.maximum(_SWEEP_ZERO, _ACTION_IN_SWEEP)


def wrap(angle):
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


@dataclass
class Context:
    """What the controllers see in one cycle (robot frame: x ahead, y left)."""

    pose: tuple[float, float, float]
    stereo: np.ndarray  # N×2 obstacle points (stereo), robot frame
    colour: np.ndarray  # M×2 obstacle points (colour), robot frame
    plan_direction: float | None  # direction of the next waypoint, robot frame
    goal_direction: float | None
    # seconds since the map last saw each stereo / colour point (None: just now)
    stereo_age: np.ndarray | None = None
    colour_age: np.ndarray | None = None

    def points(self, source: str) -> np.ndarray:
        """The obstacle points of one source (``stereo`` or ``colour``)."""
        return self.stereo if source == "stereo" else self.colour

    def ages(self, source: str) -> np.ndarray | None:
        return self.stereo_age if source == "stereo" else self.colour_age


class Opinion(NamedTuple):
    """What one controller says in one cycle: a vote per action and which actions it vetoes."""

    votes: np.ndarray  # float, one per action
    vetoes: np.ndarray  # bool, one per action


@runtime_checkable
class Controller(Protocol):
    """A voting or vetoing controller: the arbiter knows controllers only by this."""

    name: str

    def evaluate(self, ctx: Context) -> Opinion: ...


@runtime_checkable
class BodyGuard(Protocol):
    """A controller that keeps the real body clear; the arbiter asks it when every action is vetoed."""

    def turn_blocked(self, ctx: Context) -> np.ndarray:
        """For each action: does turning in place to it sweep the guarded body into an obstacle?"""

    def reverse_blocked(self, ctx: Context, distance: float) -> bool:
        """Would backing straight up by ``distance`` bring the body too near an obstacle?"""

    def obstacle_near(self, ctx: Context, within_m: float) -> bool:
        """Is an obstacle within ``within_m`` of the circle the guarded body turns in?"""


def no_opinion() -> Opinion:
    return Opinion(np.zeros(len(ACTIONS)), np.zeros(len(ACTIONS), bool))


def gaussian(centre: float, sigma: float) -> np.ndarray:
    d = wrap(ACTIONS - centre)
    return np.exp(-0.5 * (d / sigma) ** 2)


class FollowPlan:
    name = "follow-plan"

    def __init__(self, weight: float = 1.0, sigma_deg: float = 30.0) -> None:
        self.weight, self.sigma = weight, math.radians(sigma_deg)

    def evaluate(self, ctx: Context) -> Opinion:
        votes = np.zeros(len(ACTIONS)) if ctx.plan_direction is None else \
            self.weight * gaussian(ctx.plan_direction, self.sigma)
        return Opinion(votes, np.zeros(len(ACTIONS), bool))


class GoalHeading(FollowPlan):
    name = "goal-heading"

    def evaluate(self, ctx: Context) -> Opinion:
        votes = np.zeros(len(ACTIONS)) if ctx.goal_direction is None else \
            self.weight * gaussian(ctx.goal_direction, self.sigma)
        return Opinion(votes, np.zeros(len(ACTIONS), bool))


class Avoid:
    """Negative votes: per direction, the nearest sensed obstacle's, spread by a Gaussian in bearing.

    Each obstacle cell within reach votes against the directions near its bearing, the nearer
    the stronger; a direction takes the strongest of them, not their sum. A sum grew with the
    number of cells: the walls of a cul-de-sac 2-4 m away, hundreds of cells, saturated every
    direction they covered, stereo and colour together outweighed the plan, and the robot
    turned in circles towards the one open side behind it.

    Its name says ``colour`` for the colour (traversability) obstacles: ``avoid-colour``.
    """

    def __init__(self, source: str, weight: float = 1.0, sigma_deg: float = 12.0, reach_m: float = 4.0) -> None:
        self.source = source
        self.name = f"avoid-{source}"
        self.weight, self.sigma, self.reach = weight, math.radians(sigma_deg), reach_m

    def evaluate(self, ctx: Context) -> Opinion:
        points = ctx.points(self.source)
        votes = np.zeros(len(ACTIONS))
        if len(points):
            dist = np.hypot(points[:, 0], points[:, 1])
            near = (dist < self.reach) & (dist > 0.05)
            if near.any():
                bearing = np.arctan2(points[near, 1], points[near, 0])
                strength = (1.0 - dist[near] / self.reach) ** 2
                d = wrap(ACTIONS[:, None] - bearing[None, :])
                votes = -self.weight * (np.exp(-0.5 * (d / self.sigma) ** 2) * strength).max(1)
        return Opinion(votes, np.zeros(len(ACTIONS), bool))


class _Footprint:
    """The body's rectangle grown by a margin, and what turning and driving it sweeps.

    ``extra`` (per point, or one for all) grows the margin further for some points.
    """

    def __init__(self, vehicle: VehicleProfile, margin_m: float, travel_m: float) -> None:
        self.front = vehicle.front_m + margin_m
        self.rear = vehicle.rear_m + margin_m
        self.half = vehicle.width_m / 2 + margin_m
        self.travel = travel_m

    def inside(self, x: np.ndarray, y: np.ndarray, front: float | None = None, extra=0.0) -> np.ndarray:
        front = (self.front if front is None else front) + extra
        return (x <= front) & (x >= -(self.rear + extra)) & (np.abs(y) <= self.half + extra)

    def rotation_blocked(self, points: np.ndarray, extra=0.0) -> np.ndarray:
        """For each action: does turning in place to it hit an obstacle?"""
        blocked = np.zeros(len(ACTIONS), bool)
        if len(points) == 0:
            return blocked
        extra = np.broadcast_to(np.asarray(extra, np.float64), (len(points),))
        radius = np.hypot(max(self.front, self.rear) + extra, self.half + extra)
        keep = np.hypot(points[:, 0], points[:, 1]) <= radius
        points, extra = points[keep], extra[keep]
        if len(points) == 0:
            return blocked
        # hit[j]: the body, turned by sweep angle j, contains a point
        x = _SWEEP_COS * points[None, :, 0] + _SWEEP_SIN * points[None, :, 1]  # points seen from the turned body
        y = -_SWEEP_SIN * points[None, :, 0] + _SWEEP_COS * points[None, :, 1]
        hit = self.inside(x, y, extra=extra[None, :]).any(axis=1)
        # an action is blocked when any sweep angle from 0 to it hits: count hits with a running
        # sum rather than slice the sweep 72 times (0.54 -> 0.13 ms a call, a few calls a cycle)
        hits_before = np.concatenate(([0], np.cumsum(hit)))
        return hits_before[_ROTATION_HI + 1] - hits_before[_ROTATION_LO] > 0

    def translation_blocked(self, points: np.ndarray, extra=0.0) -> np.ndarray:
        if len(points) == 0:
            return np.zeros(len(ACTIONS), bool)
        extra = np.broadcast_to(np.asarray(extra, np.float64), (len(points),))[None, :]
        c, s = np.cos(ACTIONS)[:, None], np.sin(ACTIONS)[:, None]
        x = c * points[None, :, 0] + s * points[None, :, 1]
        y = -s * points[None, :, 0] + c * points[None, :, 1]
        return self.inside(x, y, self.front + self.travel, extra).any(axis=1)

    def blocked(self, points: np.ndarray, extra=0.0) -> np.ndarray:
        return self.rotation_blocked(points, extra) | self.translation_blocked(points, extra)

    def reverse_blocked(self, points: np.ndarray, distance: float) -> bool:
        """Does backing straight up by ``distance`` (no turn) sweep the footprint into a point?"""
        if len(points) == 0:
            return False
        x, y = points[:, 0], points[:, 1]
        return bool(((x <= self.front) & (x >= -self.rear - distance) & (np.abs(y) <= self.half)).any())


class Veto:
    """Vetoes every action whose rotation then 1 m of travel sweeps the pessimistic footprint into an obstacle.

    An obstacle already inside the margin (the robot came too close, or the map
    moved it) would veto every action, moving away included, and leave the robot
    standing for ever. Such an obstacle vetoes instead every turn that sweeps the
    bare body into it and every direction of travel that leads towards it: the
    robot may only back out of its margin, never go deeper.
    """

    def __init__(self, source: str, margin_m: float | None = None, travel_m: float = 1.0,
                 drift_m_per_s: float = 0.015, drift_max_m: float = 0.15,
                 vehicle: VehicleProfile | None = None) -> None:
        """``margin_m``: the safety margin round the body (default: the vehicle profile's)."""
        vehicle = vehicle or load_vehicle()
        margin_m = vehicle.safety_margin_m if margin_m is None else margin_m
        self.source = source
        self.name = f"veto-{source}"
        self.margin, self.travel = margin_m, travel_m
        self.drift_rate, self.drift_max = drift_m_per_s, drift_max_m
        self.with_margin = _Footprint(vehicle, margin_m, travel_m)
        self.bare = _Footprint(vehicle, 0.0, travel_m)
        self.backing = _Footprint(vehicle, margin_m / 2, travel_m)
        self.front, self.rear, self.half = self.with_margin.front, self.with_margin.rear, self.with_margin.half
        self.turn_radius = math.hypot(max(self.front, self.rear), self.half)  # of the grown body about its axis

    def rotation_blocked(self, points: np.ndarray) -> np.ndarray:
        return self.with_margin.rotation_blocked(points)

    def drift(self, age: np.ndarray | None, n: int) -> np.ndarray:
        """The extra margin of each point: how far the pose may have drifted since the map saw it."""
        if age is None:
            return np.zeros(n)
        return np.clip(self.drift_rate * np.nan_to_num(np.asarray(age, np.float64), nan=0.0), 0.0, self.drift_max)

    def evaluate(self, ctx: Context) -> Opinion:
        points = ctx.points(self.source)
        extra = self.drift(ctx.ages(self.source), len(points))
        if len(points):
            # A point inside the body itself cannot be there (a mapping error, or the marker of a
            # hazard the robot is standing on): it would veto every action, including moving away.
            body = self.bare.inside(points[:, 0], points[:, 1])
            points, extra = points[~body], extra[~body]
        if len(points) == 0:
            return no_opinion()
        # A point the cameras saw long ago is where the pose was then: the pose has drifted
        # since (0.20-0.33 m at 10-40 s, docs/planner.md), so its margin grows with its age.
        close = self.with_margin.inside(points[:, 0], points[:, 1])
        within = self.with_margin.inside(points[:, 0], points[:, 1], extra=extra)
        veto = self.with_margin.blocked(points[~within], extra[~within])
        aged = within & ~close  # within its grown margin only: the plain margin, and never closer
        if aged.any():
            veto |= self.with_margin.blocked(points[aged]) | self._deeper(points[aged])
        if close.any():
            near = points[close]
            veto |= self.bare.rotation_blocked(near) | self._deeper(near)
        return Opinion(np.zeros(len(ACTIONS)), veto)

    # --- BodyGuard -------------------------------------------------------------------

    def turn_blocked(self, ctx: Context) -> np.ndarray:
        return self.rotation_blocked(ctx.points(self.source))

    def obstacle_near(self, ctx: Context, within_m: float) -> bool:
        points = ctx.points(self.source)
        return bool(len(points)) and float(np.hypot(points[:, 0], points[:, 1]).min()) <= self.turn_radius + within_m

    def reverse_blocked(self, ctx: Context, distance: float) -> bool:
        """Would backing straight up by ``distance`` bring the body within half its margin of a point?

        Points already that close (or inside the body) do not block: backing away from them is the way out.
        """
        points = ctx.points(self.source)
        if len(points) == 0:
            return False
        points = points[~self.backing.inside(points[:, 0], points[:, 1])]
        return self.backing.reverse_blocked(points, distance)

    def _deeper(self, near: np.ndarray, step: float = 0.1) -> np.ndarray:
        """For each action: would its first ``step`` of travel bring the body closer to a point?"""
        def gap(x, y):
            dx = np.maximum(np.maximum(-self.bare.rear - x, x - self.bare.front), 0.0)
            return np.hypot(dx, np.maximum(np.abs(y) - self.bare.half, 0.0))

        c, s = np.cos(ACTIONS)[:, None], np.sin(ACTIONS)[:, None]
        x = c * near[None, :, 0] + s * near[None, :, 1]  # points seen from the body turned to each action
        y = -s * near[None, :, 0] + c * near[None, :, 1]
        return (gap(x - step, y) < gap(x, y) - 0.01).any(axis=1)


# Every controller by name. A source-bound controller is its class with the source filled in.
CONTROLLERS: Mapping[str, Callable[..., Controller]] = {
    "follow-plan": FollowPlan,
    "goal-heading": GoalHeading,
    "avoid-stereo": partial(Avoid, "stereo"),
    "avoid-colour": partial(Avoid, "colour"),
    "veto-stereo": partial(Veto, "stereo"),
    "veto-colour": partial(Veto, "colour"),
}


def parameters(name: str) -> dict[str, float | None]:
    """A controller's settable parameters and their defaults (its constructor's keyword arguments;
    None: the vehicle profile's value). The vehicle itself is the robot's, not a setting."""
    return {p.name: p.default for p in inspect.signature(CONTROLLERS[name]).parameters.values()
            if p.default is not inspect.Parameter.empty and p.name != "vehicle"}


def _takes_vehicle(name: str) -> bool:
    return "vehicle" in inspect.signature(CONTROLLERS[name]).parameters


def check_settings(settings: Mapping) -> None:
    """Raise ValueError naming the first unknown controller, parameter or non-number in ``settings``."""
    for name, params in settings.items():
        if name not in CONTROLLERS:
            raise ValueError(f"unknown controller {name!r}; controllers: {', '.join(CONTROLLERS)}")
        if not isinstance(params, Mapping):
            raise ValueError(f"{name}: parameters must be a mapping")
        allowed = parameters(name)
        for key, value in params.items():
            if key not in allowed:
                raise ValueError(f"{name}.{key}: unknown parameter (allowed: {', '.join(allowed)})")
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise ValueError(f"{name}.{key}: must be a number, got {value!r}")


def build(names: tuple[str, ...], settings: Mapping | None = None,
          vehicle: VehicleProfile | None = None) -> list[Controller]:
    """The named controllers, with parameters from ``settings`` ({name: {param: value}}), for ``vehicle``'s body."""
    settings = settings or {}
    check_settings(settings)
    vehicle = vehicle or load_vehicle()
    return [CONTROLLERS[name](**settings.get(name, {}), **({"vehicle": vehicle} if _takes_vehicle(name) else {}))
            for name in names]
