"""Hazards the robot learns the hard way: bumper hits, motor-current spikes,
wheel slip — each placed where it happened, for the mapper's hazard map.

- A bumper hit is placed at the middle of the front face (the bump switch).
- A current spike (either motor above ``current_high_a`` for
  ``current_hold_s`` with the wheels stalled; a hard start or a quick turn
  draws as much, but with the wheels turning) means the robot pushes against something ahead: placed
  at the front face too.
- Slip: the wheels travelled much farther than the robot moved. Robot motion
  comes from GPS, averaged over one second at each end of a three-second
  window, so GPS noise is averaged down and its slowly wandering error
  cancels. A milder slip, which over three seconds hides in GPS's margin
  (mud_field's mud at 0.8 m/s: the robot makes 56 % of the wheels' travel),
  shows over six: there the pose's own displacement (the wheels between fixes)
  is held against GPS's, chord against chord, so an arc is no slip. (Wheels
  and gyro disagreeing on yaw is not used: tyres scrub in every hard turn,
  and that is no hazard.) Placed under the drive wheels, at the mean position
  over the window where it happened.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from lagr.vehicle.vehicle_profile import VehicleProfile, load_vehicle

BUMPER, MOTOR_CURRENT, WHEEL_SLIP = 0, 1, 2


@dataclass
class HazardParams:
    current_high_a: float = 12.0
    current_low_a: float = 8.0
    current_hold_s: float = 0.6  # longer than the current of a hard start or a quick turn
    stall_speed: float = 0.15  # m/s: wheels slower than this with high current are stalled
    slip_window_s: float = 3.0
    slip_average_s: float = 1.0
    slip_min_travel_m: float = 1.0
    slip_ratio: float = 0.7  # robot motion below this share of wheel travel ...
    slip_margin_m: float = 0.3  # ... minus this GPS margin, is slip
    slip_long_window_s: float = 6.0  # the same test over this window, the pose's displacement for the wheels'
    repeat_s: float = 1.0  # at most one hazard of a kind per this interval


@dataclass
class Hazard:
    kind: int
    x: float
    y: float
    magnitude: float
    time: float


class HazardDetector:
    def __init__(self, params: HazardParams | None = None, vehicle: VehicleProfile | None = None) -> None:
        self.params = params or HazardParams()
        self.vehicle = vehicle or load_vehicle()
        self._bumper = False
        self._current_since: float | None = None
        self._current_armed = True
        self._last: dict[int, float] = {}
        # t, gps x, gps y, wheel travel, yaw mismatch, pose x, pose y
        self._gps: deque[tuple[float, ...]] = deque()
        self._wheel_travel = 0.0
        self._yaw_mismatch = 0.0
        self.counts = {BUMPER: 0, MOTOR_CURRENT: 0, WHEEL_SLIP: 0}
        self.grip = 1.0  # robot motion over wheel travel in the last window (1 = no slip)
        self.unexplained_m = 0.0  # wheel travel the robot did not make in the last window, while slipping
        self.slip_since: float | None = None  # start of the window that found the slip, while slipping
        self.slip_began = False  # slip found at the last fix and not at the one before

    def front_point(self, pose: tuple[float, float, float]) -> tuple[float, float]:
        """Where the body's front is: what a bump or a stalled push met."""
        x, y, yaw = pose
        front = self.vehicle.front_m
        return x + front * math.cos(yaw), y + front * math.sin(yaw)

    def _emit(self, kind: int, point: tuple[float, float], magnitude: float, now: float) -> list[Hazard]:
        if now - self._last.get(kind, -math.inf) < self.params.repeat_s:
            return []
        self._last[kind] = now
        self.counts[kind] += 1
        return [Hazard(kind, point[0], point[1], magnitude, now)]

    def bumper(self, closed: bool, pose, now: float) -> list[Hazard]:
        out = []
        if closed and not self._bumper:
            self._last.pop(BUMPER, None)  # every new press counts
            out = self._emit(BUMPER, self.front_point(pose), 1.0, now)
        self._bumper = closed
        return out

    def currents(self, left_a: float, right_a: float, pose, now: float, wheel_speed: float = 0.0) -> list[Hazard]:
        """High current with the wheels (nearly) stopped: a stalled motor pushing on something.

        High current while the wheels turn is accelerating or turning hard, not a hazard;
        wheels spinning without moving the robot are reported as slip instead.
        """
        p = self.params
        peak = max(left_a, right_a) if abs(wheel_speed) < p.stall_speed else 0.0
        if peak < p.current_low_a:
            self._current_since, self._current_armed = None, True
            return []
        if peak < p.current_high_a:
            self._current_since = None
            return []
        if self._current_since is None:
            self._current_since = now
        if now - self._current_since >= p.current_hold_s:
            return self._emit(MOTOR_CURRENT, self.front_point(pose), peak, now)
        return []

    def wheels(self, distance: float, wheel_rate: float, gyro_rate: float, dt: float) -> None:
        """Accumulate wheel travel and wheel-vs-gyro yaw mismatch."""
        self._wheel_travel += abs(distance)
        self._yaw_mismatch += (wheel_rate - gyro_rate) * dt

    def gps(self, gx: float, gy: float, pose, now: float) -> list[Hazard]:
        p = self.params
        self.slip_began = False
        self._gps.append((now, gx, gy, self._wheel_travel, self._yaw_mismatch, pose[0], pose[1]))
        while self._gps and now - self._gps[0][0] > max(p.slip_window_s, p.slip_long_window_s):
            self._gps.popleft()
        samples = np.array(self._gps)
        short = samples[samples[:, 0] >= now - p.slip_window_s]
        if now - short[0, 0] < p.slip_window_s - 0.25:
            return []
        moved, travel, mismatch = self._motion(short, now, travel_column=3)
        slipping = self._slipping(moved, travel)
        window = short
        if not slipping and now - samples[0, 0] >= p.slip_long_window_s - 0.25:
            moved, travel, mismatch = self._motion(samples, now, travel_column=None)
            slipping = self._slipping(moved, travel)
            window = samples
        self.grip = min(1.0, moved / travel) if slipping else 1.0
        self.unexplained_m = max(0.0, travel - moved) if slipping else 0.0
        self.slip_began = slipping and self.slip_since is None
        self.slip_since = float(window[0, 0]) if slipping else None
        if slipping:
            ratio = 1.0 - moved / travel if travel > 0 else 1.0
            where = window[:, 5:7].mean(axis=0)
            return self._emit(WHEEL_SLIP, (float(where[0]), float(where[1])), max(ratio, min(1.0, mismatch)), now)
        return []

    def _motion(self, samples: np.ndarray, now: float, travel_column: int | None) -> tuple[float, float, float]:
        """GPS displacement over ``samples`` (a second averaged at each end), the wheels' travel
        (``travel_column``) or, without one, the pose's displacement, and the yaw mismatch."""
        p = self.params
        early = samples[samples[:, 0] <= samples[0, 0] + p.slip_average_s]
        late = samples[samples[:, 0] >= now - p.slip_average_s]
        moved = float(np.hypot(*(late[:, 1:3].mean(0) - early[:, 1:3].mean(0))))
        if travel_column is None:
            travel = float(np.hypot(*(late[:, 5:7].mean(0) - early[:, 5:7].mean(0))))
        else:
            travel = float(late[:, travel_column].mean() - early[:, travel_column].mean())
        mismatch = abs(float(late[:, 4].mean() - early[:, 4].mean()))  # kept in the window for diagnosis
        return moved, travel, mismatch

    def _slipping(self, moved: float, travel: float) -> bool:
        p = self.params
        return travel >= p.slip_min_travel_m and moved < p.slip_ratio * travel - p.slip_margin_m
