"""The vehicle's side of the CAN bus: it obeys DRIVE_CMD and reports its state.

Feedback frames go out at the cycle times of the DBC; DRIVE_CMD frames are
checked (DBC, checksum, ranges) and a vehicle-side watchdog stops the motors
and raises ``WatchdogFault`` when no valid command has come for 100 ms of
sim time. An e-stop stops the motors whatever the commands; radio control,
while active, drives the vehicle and is reported in ``Mode`` and on
RC_COMMAND.
"""

from __future__ import annotations

import logging
from collections import Counter

import can

from lagr import can_db
from sim_bridge.sensors import Sensors
from sim_bridge.vehicle import Vehicle

log = logging.getLogger("sim")

FEEDBACK = ("WHEEL_SPEEDS", "ENCODERS", "MOTOR_CURRENTS", "VEHICLE_STATUS", "RC_COMMAND", "IMU_RATES", "IMU_ACCEL",
            "IMU_ATTITUDE", "GPS_POSITION", "GPS_STATUS")


class VehicleCanSide:
    def __init__(self, bus: can.BusABC, vehicle: Vehicle, sensors: Sensors) -> None:
        self.bus = bus
        self.batch = hasattr(bus, "send_batch")  # a cycle's frames as one sample (the zenoh bus)
        self.vehicle = vehicle
        self.sensors = sensors
        self.counters = can_db.CounterSource()
        self.rolling = can_db.RollingCounter()
        self.rejected: Counter[str] = Counter()
        self.commands = 0
        self.last_command_time: float | None = None
        self.watchdog_fault = False
        self.estop = False
        self.rc_active = False
        self.rc_speeds = (0.0, 0.0)
        self._commanded = (0.0, 0.0)
        self._next_due = {name: 0.0 for name in FEEDBACK}
        self.sent = 0

    def poll(self, now: float) -> None:
        """Take every frame waiting on the bus."""
        while True:
            frame = self.bus.recv(timeout=0)
            if frame is None:
                break
            if frame.arbitration_id != can_db.frame_id("DRIVE_CMD"):
                continue  # our own feedback, or other nodes' traffic
            try:
                _, signals = can_db.decode(frame)
            except can_db.CanFrameError as exc:
                self.rejected[exc.kind] += 1
                continue
            if not self.rolling.check("DRIVE_CMD", signals["Counter"]):
                self.rejected["counter_skip"] += 1  # counted, still obeyed: a lost frame is not a bad one
            self.commands += 1
            self.last_command_time = now
            enabled = signals["Enable"] >= 0.5
            self._commanded = (signals["LeftSpeed"], signals["RightSpeed"]) if enabled else (0.0, 0.0)

    def apply(self, now: float) -> None:
        """Decide the wheel set-points from commands, watchdog, e-stop and radio."""
        stale = self.last_command_time is None or now - self.last_command_time > can_db.COMMAND_TIMEOUT_S
        if stale and not self.watchdog_fault and self.last_command_time is not None:
            log.warning("vehicle watchdog: no valid DRIVE_CMD for %.0f ms, motors stopped",
                        can_db.COMMAND_TIMEOUT_S * 1000)
        self.watchdog_fault = stale and self.last_command_time is not None
        if self.estop:
            targets = (0.0, 0.0)
        elif self.rc_active:
            targets = self.rc_speeds
        elif stale:
            targets = (0.0, 0.0)
        else:
            targets = self._commanded
        self.vehicle.set_wheel_targets(*targets)

    def mode(self) -> int:
        if self.estop:
            return can_db.MODES["STOPPED"]
        return can_db.MODES["RC"] if self.rc_active else can_db.MODES["AUTO"]

    def send_due(self, now: float) -> None:
        """Send every feedback frame whose cycle has come round."""
        due = [name for name in FEEDBACK if now + 1e-9 >= self._next_due[name]]
        if not due:
            return
        values: dict[str, dict[str, float]] = {}
        if any(n.startswith("IMU") for n in due):
            values.update(self.sensors.imu())
        if any(n.startswith("GPS") for n in due):
            values.update(self.sensors.gps(now))
        if any(n in ("WHEEL_SPEEDS", "ENCODERS", "MOTOR_CURRENTS") for n in due):
            values.update(self.sensors.wheels())
        values["VEHICLE_STATUS"] = {
            "Bumper": int(self.vehicle.bumper), "EStop": int(self.estop), "Mode": self.mode(),
            "WatchdogFault": int(self.watchdog_fault), "MotorFault": 0,
        }
        values["RC_COMMAND"] = {"LeftSpeed": self.rc_speeds[0], "RightSpeed": self.rc_speeds[1],
                                "Active": int(self.rc_active)}
        frames = []
        for name in due:
            signals = dict(values[name])
            if can_db.has_counter(name):
                signals["Counter"] = self.counters.next(name)
            frames.append(can_db.encode(name, signals, timestamp=now))
            period = can_db.cycle_time_s(name)
            self._next_due[name] = max(self._next_due[name] + period, now + period * 0.5)
        if self.batch:
            self.bus.send_batch(frames)  # one Zenoh sample for the cycle's frames (lagr.can_zenoh)
        else:
            for frame in frames:
                self.bus.send(frame)
        self.sent += len(frames)
