"""What a turn really sweeps: the arbiter's "turn, then drive" commands rolled
forward through the low-level computer and the vehicle.

The vetoes used to judge each action's rotation as a turn from standstill,
from the present heading to the action's. A robot already turning at
1.5 rad/s turns on for 20-35° after it is told to stop or to turn the other
way (`lagr experiment coast`), and a turn toward an action runs past it.
The chain is slow: the low-level computer ramps each wheel at 1.5 m/s², so a
robot driving at 0.8 m/s takes 0.8 s to bring a wheel to a turn in place;
the drive frame reaches the wheels about 0.04 s later; the wheels follow
with a 0.12 s lag and the body's yaw rate follows the wheels with another
0.12 s (fitted to a recording of `random_cul_de_sac_1`: 0.046 rad/s RMS from
the drive frames to the true yaw rate). On that world the turn the body was
still in swung the robot's tail, 0.75 m behind the turning axis, into a log
the vetoes had judged clear.

So, per action, :meth:`TurnModel.swept` plays the closed loop forward for
0.6 s, what the robot is committed to whatever it is told next: every cycle
the arbiter commands turn-then-drive toward the action from the heading it
has reached, the wheel set-points ramp toward the command, the wheels and
then the body follow, and the least and greatest heading the body passes
through is kept. The vetoes sweep the footprint over that span joined with
the turn from standstill (``Arbiter.turn_spans``). The arbiter cannot see
the wheel set-points, but it knows its own commands and the ramp:
:class:`VehicleObserver` runs the same chain on the commands it sent, and the
roll-out starts from that state, with the body's measured yaw rate in place
of the modelled one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lagr import robot

HALF_TRACK_M = robot.WHEEL_SEPARATION_M / 2
SETTLED_STEPS = 250  # 5 s of 20 ms steps: from any state the chain has reached its command by then


@dataclass(frozen=True)
class TurnModel:
    # the arbiter's turn-then-drive (planner_host.arbiter.DriveParams)
    turn_gain: float = 2.5
    max_yaw_rate: float = 1.5
    max_speed: float = 0.8
    drive_within_rad: float = math.radians(40.0)
    cycle_s: float = 0.1  # the arbiter's period: each command holds this long
    # the low-level computer (lowlevel.commands.CommandLimits): each wheel's set-point ramps this fast
    wheel_accel: float = 1.5
    # the vehicle, fitted from drive frames to true yaw rate
    plant_delay_s: float = 0.04
    wheel_lag_s: float = 0.12
    body_lag_s: float = 0.12
    step_s: float = 0.02  # the low-level computer's period
    # What is committed: a wheel's ramp from a turn in place to a stop (0.26 s), the two lags and the
    # delays. Later cycles' commands decide what comes after; judged to 1.0 s, the run-on at the end
    # of the action's own turn grew with the turn the body was in, and the arbiter flipped between a
    # left and a right turn every cycle, standing still (cul_de_sac, feedback, seed 1: stuck).
    horizon_s: float = 0.6

    def command(self, error: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Turn-then-drive for a heading error (rad): (v, ω), as the arbiter sends them."""
        omega = np.clip(self.turn_gain * error, -self.max_yaw_rate, self.max_yaw_rate)
        v = np.where(np.abs(error) < self.drive_within_rad,
                     self.max_speed * np.cos(error * (math.pi / 2) / self.drive_within_rad), 0.0)
        return np.maximum(v, 0.0), omega

    def swept(self, actions: np.ndarray, state: VehicleState, yaw_rate: float) -> tuple[np.ndarray, np.ndarray]:
        """The least and greatest heading (rad, from now) the body passes through on its way to each action."""
        n = len(actions)
        pipe = [np.full((2, n), s[:, None]) for s in state.pipe]  # set-points on their way to the wheels
        setpoint = np.repeat(state.setpoint[:, None], n, axis=1)
        wheels = np.repeat(state.wheels[:, None], n, axis=1)
        rate = np.full(n, float(yaw_rate))
        heading = np.zeros(n)
        lo, hi = np.zeros(n), np.zeros(n)
        ramp = self.wheel_accel * self.step_s
        wheel_follow, body_follow = self.step_s / self.wheel_lag_s, self.step_s / self.body_lag_s
        per_cycle = max(1, int(round(self.cycle_s / self.step_s)))
        target = None
        for k in range(int(round(self.horizon_s / self.step_s))):
            if k % per_cycle == 0:  # the arbiter decides on the heading the body has reached
                v, omega = self.command(actions - heading)
                target = np.stack([v - omega * HALF_TRACK_M, v + omega * HALF_TRACK_M])
            setpoint = setpoint + np.clip(target - setpoint, -ramp, ramp)
            pipe.append(setpoint)
            wheels = wheels + (pipe.pop(0) - wheels) * wheel_follow
            rate = rate + ((wheels[1] - wheels[0]) / robot.WHEEL_SEPARATION_M - rate) * body_follow
            heading = heading + rate * self.step_s
            np.minimum(lo, heading, out=lo)
            np.maximum(hi, heading, out=hi)
        return lo, hi


@dataclass
class VehicleState:
    """The chain's state: wheel set-points (left, right), those on their way, the wheels' speeds."""

    setpoint: np.ndarray = field(default_factory=lambda: np.zeros(2))
    pipe: list[np.ndarray] = field(default_factory=list)
    wheels: np.ndarray = field(default_factory=lambda: np.zeros(2))


class VehicleObserver:
    """The arbiter's own commands run through :class:`TurnModel`'s chain: where the set-points and wheels are."""

    def __init__(self, model: TurnModel) -> None:
        self.model = model
        delay = int(round(model.plant_delay_s / model.step_s))
        self.state = VehicleState(pipe=[np.zeros(2) for _ in range(delay)])
        self._target = np.zeros(2)
        self._time: float | None = None

    def advance(self, now: float) -> VehicleState:
        """Run the chain on the last command up to ``now``; returns the state there."""
        if self._time is None:
            self._time = now
        m, s = self.model, self.state
        ramp = m.wheel_accel * m.step_s
        steps = int((now - self._time) / m.step_s + 1e-6)
        self._time += steps * m.step_s
        for _ in range(min(steps, SETTLED_STEPS)):  # after a long pause the chain has settled anyway
            s.setpoint = s.setpoint + np.clip(self._target - s.setpoint, -ramp, ramp)
            s.pipe.append(s.setpoint)
            s.wheels = s.wheels + (s.pipe.pop(0) - s.wheels) * (m.step_s / m.wheel_lag_s)
        return s

    def commanded(self, now: float, v: float, omega: float) -> None:
        """The command sent at ``now`` (the wheels take it from the low-level computer's next frame)."""
        self.advance(now)
        self._target = np.array([v - omega * HALF_TRACK_M, v + omega * HALF_TRACK_M])
