"""What every simulated base does alike on its CAN bus, whatever its protocol: the command watchdog, who
drives (e-stop, radio, commands), and sending each feedback frame on its cycle.

A protocol's side (:class:`sim_bridge.vehicle_can.VehicleCanSide`, :class:`sim_bridge.agilex_can.AgileXCanSide`)
says which frames it sends and how (``FEEDBACK``, :meth:`SimulatedBase.feedback_frames`,
:meth:`SimulatedBase.cycle_time_s`), how long its watchdog waits (``COMMAND_TIMEOUT_S``), whether it obeys
commands now (:meth:`SimulatedBase.obeys_commands`) and the wheel speeds they ask for.
"""

from __future__ import annotations

import logging
from collections import Counter

import can

from sim_bridge.sensors import Sensors
from sim_bridge.vehicle import Vehicle

log = logging.getLogger("sim")


class SimulatedBase:
    FEEDBACK: tuple[str, ...] = ()
    COMMAND_TIMEOUT_S = 0.1
    TIMEOUT_WARNING = "vehicle watchdog: no valid command for %.0f ms, motors stopped"

    def __init__(self, bus: can.BusABC, vehicle: Vehicle, sensors: Sensors) -> None:
        self.bus = bus
        self.batch = hasattr(bus, "send_batch")  # a cycle's frames as one sample (the zenoh bus)
        self.vehicle = vehicle
        self.sensors = sensors
        self.rejected: Counter[str] = Counter()
        self.commands = 0
        self.last_command_time: float | None = None
        self.watchdog_fault = False
        self.estop = False
        self.rc_active = False
        self.rc_speeds = (0.0, 0.0)  # wheel speeds the radio asks for
        self._next_due = {name: 0.0 for name in self.FEEDBACK}
        self.sent = 0

    # --- what a protocol says ------------------------------------------------------

    def obeys_commands(self) -> bool:
        """Whether the base takes commands now (an AgileX base only in CAN command mode)."""
        return True

    def commanded_wheel_speeds(self) -> tuple[float, float]:
        raise NotImplementedError

    def before_apply(self) -> None:
        """The protocol's own state changes at each step, before the wheels are decided."""

    def feedback_frames(self, due: list[str], now: float) -> list[can.Message]:
        raise NotImplementedError

    def cycle_time_s(self, name: str) -> float:
        raise NotImplementedError

    # --- alike for every base ------------------------------------------------------

    def apply(self, now: float) -> None:
        """Decide the wheel set-points from the e-stop, the radio, the watchdog and the commands."""
        self.before_apply()
        stale = self.last_command_time is None or now - self.last_command_time > self.COMMAND_TIMEOUT_S
        if stale and not self.watchdog_fault and self.last_command_time is not None:
            log.warning(self.TIMEOUT_WARNING, self.COMMAND_TIMEOUT_S * 1000)
        self.watchdog_fault = stale and self.last_command_time is not None
        if self.estop:
            targets = (0.0, 0.0)
        elif self.rc_active:
            targets = self.rc_speeds
        elif stale or not self.obeys_commands():
            targets = (0.0, 0.0)
        else:
            targets = self.commanded_wheel_speeds()
        self.vehicle.set_wheel_targets(*targets)

    def send_due(self, now: float) -> None:
        """Send every feedback frame whose cycle has come round."""
        due = [name for name in self.FEEDBACK if now + 1e-9 >= self._next_due[name]]
        if not due:
            return
        frames = self.feedback_frames(due, now)
        for name in due:
            period = self.cycle_time_s(name)
            self._next_due[name] = max(self._next_due[name] + period, now + period * 0.5)
        if self.batch:
            self.bus.send_batch(frames)  # one Zenoh sample for the cycle's frames (lagr.vehicle.can_zenoh)
        else:
            for frame in frames:
                self.bus.send(frame)
        self.sent += len(frames)
