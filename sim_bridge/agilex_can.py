"""An AgileX protocol-V2 base's side of the CAN bus, as the vendor documents the base (Scout 2.0, Scout Mini).

- It powers up in standby: motion commands (0x111) are ignored until a
  control-mode frame (0x421, byte 0 = 0x01) puts it in CAN command mode.
- In CAN mode it drives at the commanded linear (mm/s) and angular
  (0.001 rad/s) velocity; with no 0x111 for 500 ms (its communication
  protection) it stops, and reports the high-level communication error bit.
- The radio, when active, has authority: 0x211 reports remote-control mode
  and the base drives as the sticks say; when it is switched off the base is
  back in standby. An e-stop stops it whatever comes.
- It reports 0x211 every 100 ms, and 0x221 motion state, 0x251..0x254 motor
  speed and current, 0x261..0x264 driver state and 0x311 odometry (each
  side's cumulative travel, mm) every 20 ms, big-endian as the DBC declares.

What every simulated base does alike (the watchdog, who drives, the frames' cycles) is
:class:`sim_bridge.simulated_base.SimulatedBase`'s, so the simulator runs either protocol.
"""

from __future__ import annotations

import math
from collections import Counter

import can

from lagr.vehicle import agilex
from lagr.vehicle.can_db import CanFrameError
from sim_bridge.sensors import Sensors
from sim_bridge.simulated_base import SimulatedBase
from sim_bridge.vehicle import Vehicle

FEEDBACK = ("SYSTEM_STATE", "MOTION_STATE", *(f"ACTUATOR_HS_{m}" for m in range(1, agilex.MOTORS + 1)),
            *(f"ACTUATOR_LS_{m}" for m in range(1, agilex.MOTORS + 1)), "ODOMETRY")
BATTERY_V = 26.4
HL_COMM_ERROR = 0x0200  # agilex.ERROR_BITS: the host stopped commanding


class AgileXCanSide(SimulatedBase):
    FEEDBACK = FEEDBACK
    COMMAND_TIMEOUT_S = agilex.PROTECTION_S
    TIMEOUT_WARNING = "base communication protection: no motion command for %.0f ms, stopped"

    def __init__(self, bus: can.BusABC, vehicle: Vehicle, sensors: Sensors) -> None:
        super().__init__(bus, vehicle, sensors)
        self.db = agilex.database()
        self.mode_frames = 0
        self.control_mode = agilex.STANDBY
        self._commanded = (0.0, 0.0)  # (v, omega)
        self._counts: Counter[str] = Counter()
        self._ids = {self.db.frame_id("MOTION_COMMAND"): "MOTION_COMMAND",
                     self.db.frame_id("CONTROL_MODE_CONFIG"): "CONTROL_MODE_CONFIG"}

    def poll(self, now: float) -> None:
        """Take every frame waiting on the bus."""
        while (frame := self.bus.recv(timeout=0)) is not None:
            if frame.arbitration_id not in self._ids:
                continue  # our own feedback, or other nodes' traffic
            try:
                name, signals = self.db.decode(frame)
            except CanFrameError as exc:
                self.rejected[exc.kind] += 1
                continue
            if name == "CONTROL_MODE_CONFIG":
                self.mode_frames += 1
                if not self.rc_active:
                    self.control_mode = int(signals["Mode"])
            elif self.control_mode == agilex.CAN_COMMAND:
                self.commands += 1
                self.last_command_time = now
                self._commanded = (signals["LinearVelocity"], signals["AngularVelocity"])

    def before_apply(self) -> None:
        if self.rc_active:
            self.control_mode = agilex.REMOTE_CONTROL
        elif self.control_mode == agilex.REMOTE_CONTROL:
            self.control_mode = agilex.STANDBY  # the radio switched off: back to standby, as at power-up

    def obeys_commands(self) -> bool:
        return self.control_mode == agilex.CAN_COMMAND

    def commanded_wheel_speeds(self) -> tuple[float, float]:
        return self.vehicle.vehicle.wheel_speeds(*self._commanded)

    def _signals(self, name: str) -> dict[str, float]:
        v = self.vehicle
        if name == "SYSTEM_STATE":
            error = HL_COMM_ERROR if self.watchdog_fault else 0
            self._counts[name] = (self._counts[name] + 1) % 256
            return {"VehicleState": agilex.ESTOP if self.estop else agilex.NORMAL,
                    "ControlMode": self.control_mode, "BatteryVoltage": BATTERY_V, "ErrorCode": error,
                    "Count": self._counts[name]}
        if name == "MOTION_STATE":
            # the base's own estimate of its twist, from its wheels: slip included, as a real one's is
            forward, omega = v.vehicle.twist(v.left.speed, v.right.speed)
            return {"LinearVelocity": forward, "AngularVelocity": omega}
        if name == "ODOMETRY":
            return {"LeftWheel": v.left.distance, "RightWheel": v.right.distance}
        motor = int(name.rsplit("_", 1)[1])
        # Which motor drives which wheel is not in the protocol's documents; here 1 and 4 are the right side's.
        wheel = v.right if motor in (1, 4) else v.left
        if name.startswith("ACTUATOR_HS"):
            rpm = wheel.speed / (2 * math.pi * v.vehicle.wheel_radius_m) * 60.0
            return {"Rpm": rpm, "Current": wheel.current(v.params), "PulseCount": 0}
        return {"DriverVoltage": BATTERY_V, "DriverTemp": 30, "MotorTemp": 30, "DriverState": 0x40}

    def cycle_time_s(self, name: str) -> float:
        return self.db.cycle_time_s(name)

    def feedback_frames(self, due: list[str], now: float) -> list[can.Message]:
        return [self.db.encode(name, self._signals(name), timestamp=now) for name in due]
