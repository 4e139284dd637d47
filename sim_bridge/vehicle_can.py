"""The vehicle's side of the CAN bus: it obeys DRIVE_CMD and reports its state.

Feedback frames go out at the cycle times of the DBC; DRIVE_CMD frames are
checked (DBC, checksum, ranges) and a vehicle-side watchdog stops the motors
and raises ``WatchdogFault`` when no valid command has come for 100 ms of
sim time. An e-stop stops the motors whatever the commands; radio control,
while active, drives the vehicle and is reported in ``Mode`` and on
RC_COMMAND.
"""

from __future__ import annotations

import can

from lagr.vehicle import can_db
from sim_bridge.sensors import Sensors
from sim_bridge.simulated_base import SimulatedBase
from sim_bridge.vehicle import Vehicle

FEEDBACK = ("WHEEL_SPEEDS", "ENCODERS", "MOTOR_CURRENTS", "VEHICLE_STATUS", "RC_COMMAND", "IMU_RATES", "IMU_ACCEL",
            "IMU_ATTITUDE", "GPS_POSITION", "GPS_STATUS")


class VehicleCanSide(SimulatedBase):
    FEEDBACK = FEEDBACK
    COMMAND_TIMEOUT_S = can_db.COMMAND_TIMEOUT_S
    TIMEOUT_WARNING = "vehicle watchdog: no valid DRIVE_CMD for %.0f ms, motors stopped"

    def __init__(self, bus: can.BusABC, vehicle: Vehicle, sensors: Sensors) -> None:
        super().__init__(bus, vehicle, sensors)
        self.counters = can_db.CounterSource()
        self.rolling = can_db.RollingCounter()
        self._commanded = (0.0, 0.0)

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

    def commanded_wheel_speeds(self) -> tuple[float, float]:
        return self._commanded

    def mode(self) -> int:
        if self.estop:
            return can_db.MODES["STOPPED"]
        return can_db.MODES["RC"] if self.rc_active else can_db.MODES["AUTO"]

    def cycle_time_s(self, name: str) -> float:
        return can_db.cycle_time_s(name)

    def feedback_frames(self, due: list[str], now: float) -> list[can.Message]:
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
        return frames
