"""The arbiter (DAMN): sum the votes, drop every vetoed action, take the best;
turn it into a twist by "turn, then drive"; and the paper's feedback (§IV):
when the direction the plan asks for is vetoed, a small intraversable point
goes into the map where the plan runs into the kinematic obstruction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lagr.vehicle.vehicle_profile import VehicleProfile, load_vehicle
from planner_host.controllers import ACTIONS, BodyGuard, Context, Controller, wrap


@dataclass
class Decision:
    index: int  # chosen action, -1 when stopped
    votes: np.ndarray  # controllers × actions
    vetoes: np.ndarray
    total: np.ndarray
    vetoed: np.ndarray
    v: float
    omega: float
    plan_index: int  # action nearest the plan direction, -1 without a plan
    plan_vetoed: bool
    reversing: bool = False  # every action vetoed and no turn safe: backing straight out


@dataclass
class DriveParams:
    max_speed: float = 0.8
    turn_gain: float = 2.5  # aggressive: the robot turns to the direction, then drives
    max_yaw_rate: float = 1.5
    drive_within_rad: float = math.radians(40.0)
    reverse_speed: float = 0.25  # backing out of a dead end: slow, the cameras look ahead
    reverse_clear_m: float = 0.5  # ... only while this much room behind is free
    # Near obstacles the body turns slowly. From a turn at ω it turns on ω × 0.4 s (a planner
    # cycle, the message path, the motors' lag) + ω² / 11.6 rad/s² (the low-level host's
    # wheel ramps) after it is told to stop: 35° from 1.5 rad/s, 15° from 0.6 rad/s. A sweep
    # judged from standstill does not see that run-on; at the lower rate it stays small.
    near_m: float = 0.5  # an obstacle within this of the circle the grown body turns in ...
    near_yaw_rate: float = 0.6  # ... caps the turn at this


class Arbiter:
    """Combines the opinions of any controllers (``planner_host.controllers.Controller``).

    It asks those that guard the body (``BodyGuard``) how to get out when every action is vetoed.
    """

    def __init__(self, controllers: list[Controller], drive: DriveParams | None = None) -> None:
        self.controllers = list(controllers)
        self.drive = drive or DriveParams()
        self._guards = [c for c in self.controllers if isinstance(c, BodyGuard)]

    @staticmethod
    def _plan_vetoed(plan_direction: float, vetoed: np.ndarray) -> bool:
        """Is the plan's direction vetoed: both actions either side of it (or the one it hits)?

        The plan's direction is continuous, the actions 5° apart. Through a gap that only the
        straight line fits (`narrow_passage`: 1.10 m for the 0.90 m body plus margin) a plan
        3° off the line rounded to the vetoed 5° action, while 0° was free and the robot took
        it: the feedback still marked the gap and the robot never drove through.
        """
        step = ACTIONS[1] - ACTIONS[0]
        beside = np.abs(wrap(ACTIONS - plan_direction)) < step - 1e-9
        return bool(vetoed[beside].all()) if beside.any() else False

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.controllers]

    def decide(self, ctx: Context) -> Decision:
        results = [c.evaluate(ctx) for c in self.controllers]
        votes = np.array([r[0] for r in results])
        vetoes = np.array([r[1] for r in results])
        total = votes.sum(axis=0)
        vetoed = vetoes.any(axis=0)
        plan_index = -1 if ctx.plan_direction is None else int(np.argmin(np.abs(wrap(ACTIONS - ctx.plan_direction))))
        plan_vetoed = plan_index >= 0 and self._plan_vetoed(ctx.plan_direction, vetoed)
        if not vetoed.all():
            index = int(np.argmax(np.where(vetoed, -np.inf, total)))
            heading_error = float(ACTIONS[index])
            v, omega = self._turn_then_drive(heading_error, self._yaw_rate_cap(ctx))
            return Decision(index, votes, vetoes, total, vetoed, v, omega, plan_index, plan_vetoed)
        # everything is vetoed: turn in place only where the rotation itself is safe, never drive
        safe = np.abs(ACTIONS) > 1e-6  # "turn by nothing" is standing still, not a way out
        for guard in self._guards:
            safe &= ~guard.turn_blocked(ctx)
        if safe.any() and np.isfinite(total[safe]).any():
            index = int(np.argmax(np.where(safe, total, -np.inf)))
            _, omega = self._turn_then_drive(float(ACTIONS[index]), self._yaw_rate_cap(ctx))
            return Decision(index, votes, vetoes, total, vetoed, 0.0, omega, plan_index, plan_vetoed)
        # Wedged: obstacles beside the body block every turn and the way ahead is shut. The way
        # it came in is behind it; back straight out while that stays clear (the map remembers
        # what the cameras saw there), until a turn is safe again.
        d = self.drive
        if self._guards and not any(g.reverse_blocked(ctx, d.reverse_clear_m) for g in self._guards):
            return Decision(-1, votes, vetoes, total, vetoed, -d.reverse_speed, 0.0, plan_index, plan_vetoed,
                            reversing=True)
        return Decision(-1, votes, vetoes, total, vetoed, 0.0, 0.0, plan_index, plan_vetoed)

    def _yaw_rate_cap(self, ctx: Context) -> float:
        """The fastest turn allowed here: slow when any vetoing source sees an obstacle near the
        circle the grown body turns in (see ``DriveParams.near_m``)."""
        d = self.drive
        if any(g.obstacle_near(ctx, d.near_m) for g in self._guards):
            return min(d.near_yaw_rate, d.max_yaw_rate)
        return d.max_yaw_rate

    def _turn_then_drive(self, heading_error: float, max_yaw_rate: float) -> tuple[float, float]:
        d = self.drive
        omega = float(np.clip(d.turn_gain * heading_error, -max_yaw_rate, max_yaw_rate))
        if abs(heading_error) >= d.drive_within_rad:
            return 0.0, omega
        v = d.max_speed * math.cos(heading_error * (math.pi / 2) / d.drive_within_rad)
        return max(0.0, v), omega


@dataclass
class FeedbackParams:
    radius_m: float = 0.1  # small, as the paper says: many cycles cover an obstruction
    max_rate_hz: float = 2.0
    lookahead_m: float = 2.0
    min_ahead_m: float = 0.5  # nearer plan points lie where the robot stands (drivable to the planner anyway)


class Feedback:
    """Turns a vetoed plan direction into a point in the map (see module docstring)."""

    def __init__(self, params: FeedbackParams | None = None, vehicle: VehicleProfile | None = None) -> None:
        self.params = params or FeedbackParams()
        vehicle = vehicle or load_vehicle()
        # a plan point nearer a sensed obstacle than this squeezes the body (plus margin) through it
        self.squeeze_m = vehicle.width_m / 2 + vehicle.safety_margin_m + 0.3
        self._last = -math.inf
        self.points = 0

    def point(self, now: float, decision: Decision, pose: tuple[float, float, float],
              path: np.ndarray | None, obstacles_map: np.ndarray) -> tuple[float, float] | None:
        """Where to mark the map, or None (no conflict, rate limit, nothing to mark).

        ``obstacles_map``: what the vetoes come from, stereo and colour obstacles near the
        robot, in map coordinates.
        """
        if not decision.plan_vetoed or path is None or len(path) < 2:
            return None
        if decision.vetoed.all():
            # Wedged: every direction is vetoed, the plan's among them. That says where the robot
            # stands, not where the plan runs into an obstruction, and marking it would wall the
            # robot in with points of its own making.
            return None
        if now - self._last < 1.0 / self.params.max_rate_hz:
            return None
        x, y, _ = pose
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
        ahead = path[along <= self.params.lookahead_m]
        ahead = ahead[np.hypot(ahead[:, 0] - x, ahead[:, 1] - y) >= self.params.min_ahead_m]
        if len(ahead) == 0 or len(obstacles_map) == 0:
            return None
        # the obstruction: the plan point ahead that passes closest to a sensed obstacle,
        # i.e. where the optimistic plan squeezes through what the real body cannot
        d = np.hypot(ahead[:, None, 0] - obstacles_map[None, :, 0], ahead[:, None, 1] - obstacles_map[None, :, 1])
        clearance = d.min(axis=1)
        squeezed = np.nonzero(clearance < self.squeeze_m)[0]
        if len(squeezed) == 0:
            return None
        i = squeezed[np.argmin(clearance[squeezed])]
        self._last = now
        self.points += 1
        return float(ahead[i, 0]), float(ahead[i, 1])
