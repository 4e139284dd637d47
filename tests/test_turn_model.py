"""The turn model (planner_host.turn_model) against the real parts it models:
the low-level computer's command shaper and the simulator's pymunk vehicle,
in one closed loop; and the vetoes that use it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lowlevel.commands import CommandShaper
from planner_host.arbiter import Arbiter
from planner_host.controllers import ACTIONS, FROM_REST, Context, Veto, sweep_spans
from planner_host.turn_model import TurnModel, VehicleObserver
from sim_bridge.vehicle import Vehicle
from sim_bridge.world import parse_world
from tests.helpers.worlds import world_yaml

PHYSICS_S = 0.005
FRAME_S = 0.02  # the low-level computer's drive frames
CYCLE_S = 0.1  # the arbiter's


class ClosedLoop:
    """An arbiter steering to a heading by turn-then-drive, the low-level shaper, the pymunk vehicle,
    on the distributed system's timing: the arbiter's cycle at x.x1, the low-level computer taking its
    command at the next 50 Hz frame, the frame at the wheels 0.04 s later (CAN, the vehicle's tick)."""

    def __init__(self) -> None:
        self.vehicle = Vehicle(parse_world(world_yaml("open", [], half_size=30.0, goal=(20.0, 0.0))))
        self.shaper = CommandShaper()
        self.model = TurnModel()
        self.observer = VehicleObserver(self.model)
        self.tick = 0  # of PHYSICS_S
        self.command: tuple[float, float, float] | None = None  # sent, not yet taken by the low-level computer
        self.frames: list[tuple[float, float]] = []  # drive frames on their way to the wheels

    @property
    def time(self) -> float:
        return self.tick * PHYSICS_S

    def run(self, heading: float, seconds: float) -> np.ndarray:
        """Steer to ``heading`` (map, rad) for ``seconds``; the body's unwrapped headings on the way."""
        seen = []
        per_cycle, per_frame = round(CYCLE_S / PHYSICS_S), round(FRAME_S / PHYSICS_S)
        for _ in range(int(round(seconds / PHYSICS_S))):
            t = self.time
            if self.tick % per_cycle == round(0.01 / PHYSICS_S):
                error = math.remainder(heading - self.vehicle.pose[2], 2 * math.pi)
                v, omega = (float(x[0]) for x in self.model.command(np.array([error])))
                self.command = (v, omega, t)
                self.observer.commanded(t, v, omega)
            if self.tick % per_frame == 0:
                if self.command is not None:
                    self.shaper.accept(*self.command, t)
                    self.command = None
                left, right, _ = self.shaper.step(t, FRAME_S)
                self.frames.append((left, right))
                if len(self.frames) > 2:
                    self.vehicle.set_wheel_targets(*self.frames.pop(0))
            self.vehicle.step(PHYSICS_S)
            self.tick += 1
            seen.append(self.vehicle.pose[2])
        return np.unwrap(seen)


def test_a_turn_the_other_way_coasts_on_as_the_model_says():
    loop = ClosedLoop()
    loop.run(math.radians(90.0), 0.71)  # turning left hard; the next cycle is due
    assert loop.vehicle.yaw_rate > 1.0
    start = loop.vehicle.pose[2]
    action = math.radians(-10.0)  # now a little right of where it points
    lo, hi = loop.model.swept(np.array([action]), loop.observer.advance(loop.time), loop.vehicle.yaw_rate)
    headings = loop.run(start + action, loop.model.horizon_s) - start
    # the body runs on left well past what a turn from standstill (0 ... -10°) sweeps
    assert headings.max() > math.radians(10.0)
    assert hi[0] == pytest.approx(headings.max(), abs=math.radians(5.0))
    assert lo[0] <= headings.min() + math.radians(5.0)


def test_from_standstill_the_model_adds_nothing_to_the_turn_itself():
    model = TurnModel()
    state = VehicleObserver(model).advance(0.0)
    lo, hi = model.swept(np.radians([20.0, -20.0, 90.0]), state, 0.0)
    # 0.6 s into each turn, short of its angle (a turn that also drives starts slowly: both wheels
    # ramp forward together first); the span from standstill covers the rest
    assert lo[0] == 0.0 and 0.0 < hi[0] <= math.radians(20.0)
    assert hi[1] == 0.0 and -math.radians(20.0) <= lo[1] < 0.0
    assert lo[2] == 0.0 and math.radians(20.0) < hi[2] < math.radians(90.0)


def test_the_observer_ramps_the_set_points_as_the_low_level_computer_does():
    model = TurnModel()
    observer = VehicleObserver(model)
    shaper = CommandShaper()
    for k in range(1, 21):
        if k % 5 == 1:  # the arbiter's 10 Hz
            observer.commanded((k - 1) * FRAME_S, 0.0, 1.5)
            shaper.accept(0.0, 1.5, (k - 1) * FRAME_S, (k - 1) * FRAME_S)
        left, right, _ = shaper.step(k * FRAME_S, FRAME_S)
        state = observer.advance(k * FRAME_S)
        assert state.setpoint == pytest.approx([left, right], abs=1e-9)


def test_the_veto_sees_the_tail_swing_into_a_log_on_a_coast():
    """A log behind the robot's right side: turning right by 25° swings the tail into it. A robot
    turning right fast and told to turn 10° left turns on right first: that action is vetoed, though
    from standstill it is clear."""
    veto = Veto("stereo")
    log = np.array([[-0.75 + dx, -0.7 + dy] for dx in np.linspace(-0.3, 0.3, 7) for dy in (0.0, 0.05)])
    ten_left = int(np.argmin(np.abs(ACTIONS - math.radians(10.0))))
    ctx = Context((0.0, 0.0, 0.0), log, np.zeros((0, 2)), None, None)
    _, from_rest = veto.evaluate(ctx)
    assert not from_rest[ten_left]

    arbiter = Arbiter("feedback")
    arbiter.commanded(0.0, 0.0, -1.5)
    arbiter.turn_spans(1.0, -1.5)  # a second of turning right at full rate
    coasting = Context((0.0, 0.0, 0.0), log, np.zeros((0, 2)), None, None, yaw_rate=-1.5)
    decision = arbiter.decide(coasting, now=1.0)
    assert decision.vetoes[arbiter.names.index("veto-stereo")][ten_left]


def test_spans_always_hold_the_turn_from_standstill():
    arbiter = Arbiter("feedback")
    lo, hi = arbiter.turn_spans(0.0, 0.0)
    assert (lo <= FROM_REST[0]).all() and (hi >= FROM_REST[1]).all()
    zero = FROM_REST[0][ACTIONS > 0][0]  # the sweep index of "no turn"
    lo, hi = sweep_spans(np.array([-0.001, -0.5]), np.array([0.001, 0.2]))
    assert lo[0] == hi[0] == zero  # a span that does not leave 0 is not padded
    step = math.radians(2.5)
    assert (zero - lo[1]) * step >= 0.5 + math.radians(5.0) - 1e-9  # padded by 5° where it leaves 0
    assert (hi[1] - zero) * step >= 0.2 + math.radians(5.0) - 1e-9
