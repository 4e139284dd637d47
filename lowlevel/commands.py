"""From the arbiter's twist to the wheel set-points the vehicle is sent.

The command path of the low-level computer, free of I/O so it can be tested
alone: reject commands that are not numbers, absurd or stale; clamp to the
vehicle's limits; limit accelerations; fall back to zero when no fresh
command has come for the watchdog period; and, whatever the planner says,
refuse to drive any wheel forward while the bump switch is closed (backing
away stays allowed). E-stop and radio control are the vehicle's: while
either is active the shaper sends zero with ``Enable`` off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from lagr.vehicle.vehicle_profile import VehicleProfile, load_vehicle

ABSURD_SPEED = 10.0  # m/s: beyond any ground robot, a corrupted command
ABSURD_YAW_RATE = 20.0  # rad/s


@dataclass
class CommandLimits:
    """The command shaper's limits; speed, yaw rate and acceleration are the vehicle profile's
    (:meth:`for_vehicle`), the defaults the default vehicle's."""

    max_speed: float = field(default_factory=lambda: load_vehicle().top_speed_mps)
    max_yaw_rate: float = field(default_factory=lambda: load_vehicle().max_yaw_rate_rps)
    max_accel: float = field(default_factory=lambda: load_vehicle().max_accel_mps2)  # m/s², per wheel
    # m/s, one step of DRIVE_CMD's wheel speeds: a frame moves the wheels by at least this towards
    # the target. A command that came within 0.3 ms of the last frame would otherwise be allowed
    # less than one step and first show in the next 50 Hz frame, 20 ms late.
    min_step: float = 0.001
    # no fresh command for this long -> zero: a planner cycle (0.1 s) and 20 ms of lateness. At 0.15 s
    # the vehicle, killed at 0.7 m/s, stood 0.51 s after the planner's last command, over the 0.5 s asked.
    watchdog_s: float = 0.12
    max_age_s: float = 0.5  # a command stamped longer ago than this is stale
    max_future_s: float = 0.5  # ... or this far ahead of our clock

    @classmethod
    def for_vehicle(cls, vehicle: VehicleProfile, **overrides: float) -> CommandLimits:
        return cls(max_speed=vehicle.top_speed_mps, max_yaw_rate=vehicle.max_yaw_rate_rps,
                   max_accel=vehicle.max_accel_mps2, **overrides)


class CommandRejected(ValueError):
    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class CommandShaper:
    def __init__(self, limits: CommandLimits | None = None, vehicle: VehicleProfile | None = None) -> None:
        self.vehicle = vehicle or load_vehicle()
        self.limits = limits or CommandLimits.for_vehicle(self.vehicle)
        self.target = (0.0, 0.0)  # wheel speeds the planner asks for
        self.output = (0.0, 0.0)  # wheel speeds last sent (after limits)
        self.last_command_time: float | None = None
        self.watchdog_tripped = False
        self.watchdog_trips = 0
        self.bumper = False
        self.vehicle_stopped = False  # e-stop or radio control

    def accept(self, v: float, omega: float, stamp: float, now: float) -> None:
        """Take a new (v, ω) command stamped ``stamp``; raise CommandRejected."""
        if not (math.isfinite(v) and math.isfinite(omega) and math.isfinite(stamp)):
            raise CommandRejected("not_finite", f"command ({v}, {omega}) at {stamp} is not finite")
        if abs(v) > ABSURD_SPEED or abs(omega) > ABSURD_YAW_RATE:
            raise CommandRejected("absurd", f"command ({v:.2f} m/s, {omega:.2f} rad/s) is absurd")
        if stamp < now - self.limits.max_age_s or stamp > now + self.limits.max_future_s:
            raise CommandRejected("stale", f"command stamped {stamp:.3f} s, clock is {now:.3f} s")
        lim = self.limits
        v = max(-lim.max_speed, min(lim.max_speed, v))
        omega = max(-lim.max_yaw_rate, min(lim.max_yaw_rate, omega))
        left, right = self.vehicle.wheel_speeds(v, omega)
        # keep the turn rate when a wheel saturates: scale both wheels together
        scale = max(1.0, abs(left) / lim.max_speed, abs(right) / lim.max_speed)
        self.target = (left / scale, right / scale)
        self.last_command_time = now

    def step(self, now: float, dt: float) -> tuple[float, float, bool]:
        """Wheel speeds and enable flag to send now; ``dt`` since the last send."""
        fresh = self.last_command_time is not None and now - self.last_command_time <= self.limits.watchdog_s
        if not fresh and self.last_command_time is not None and not self.watchdog_tripped:
            self.watchdog_tripped = True
            self.watchdog_trips += 1
        elif fresh:
            self.watchdog_tripped = False
        if not fresh or self.vehicle_stopped:
            out = (0.0, 0.0)  # a stop does not wait for the acceleration limit
        else:
            step = max(self.limits.max_accel * max(0.0, dt), self.limits.min_step)
            out = tuple(o + max(-step, min(step, t - o)) for o, t in zip(self.output, self.target, strict=True))
        if self.bumper:  # the reflex: no wheel drives forward, at once
            out = (min(out[0], 0.0), min(out[1], 0.0))
        self.output = out
        return out[0], out[1], fresh and not self.vehicle_stopped
