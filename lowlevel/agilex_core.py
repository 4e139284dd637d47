"""The low-level host's logic on an AgileX protocol-V2 base (Scout 2.0, Scout Mini), as the vendor documents it.

The same command shaping, watchdog, pose filter and hazards as on the lagr
protocol (:class:`lowlevel.core.LowLevelCore`); what differs is the bus:

- the base starts in standby and obeys only 0x421: the host asks for CAN
  command mode at start and again whenever 0x211 reports standby;
- the radio has authority: while 0x211 reports remote control (or an e-stop
  or an exception), the host sends zero motion and reports it in its status;
- motion goes out as 0x111 (linear m/s and angular rad/s, in the frame's mm/s
  and 0.001 rad/s) at the host's rate, 50 Hz by default, shaped by the
  vehicle profile's limits and zeroed by the host's own 120 ms watchdog, well
  inside the base's 500 ms protection;
- the pose comes from 0x311 (each side's cumulative travel, mm) and the
  base's yaw rate in 0x221 (or an IMU where the profile has one);
- 0x211's battery voltage and named error bits, and the motor currents and
  driver states of 0x251..0x264, go into the status; a motor drawing a high
  current while the base stands is the stall hazard the lagr protocol's
  currents give.

Frames that do not fit the DBC (an unknown id, a wrong length) are dropped
and counted per kind, like those of any protocol; values outside the
protocol's range likewise.
"""

from __future__ import annotations

import logging

import can

from lagr.vehicle import agilex
from lagr.vehicle.can_db import CanFrameError
from lowlevel.core import LowLevelCore

log = logging.getLogger("lowlevel")

_OWN = ("MOTION_COMMAND", "LIGHT_COMMAND", "CONTROL_MODE_CONFIG", "STATE_RESET")  # what a host sends


class AgileXCore(LowLevelCore):
    COUNTS_PER_M = 1000.0  # 0x311 counts millimetres
    ODOMETRY_FRAME = "ODOMETRY"
    database = staticmethod(agilex.database)

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        db = agilex.database()
        self._own_ids = {db.frame_id(name) for name in _OWN}
        self.control_mode: int | None = None  # as 0x211 last said
        self.vehicle_state: int | None = None
        self.battery_v: float | None = None
        self.error_code = 0
        self.motor_currents = [0.0] * agilex.MOTORS
        self.driver_states = [0] * agilex.MOTORS
        self.mode_requests = 0
        self._reported: set[str] = set()  # faults already logged

    # --- frames from the base ----------------------------------------------------------

    def frame_handlers(self) -> dict:
        return {
            "SYSTEM_STATE": self._on_system_state, "MOTION_STATE": self._on_motion_state,
            "ODOMETRY": self._on_odometry,
            **{f"ACTUATOR_HS_{motor}": self._on_actuator_hs for motor in range(1, agilex.MOTORS + 1)},
            **{f"ACTUATOR_LS_{motor}": self._on_actuator_ls for motor in range(1, agilex.MOTORS + 1)},
        }

    def on_frame(self, frame: can.Message) -> None:
        if frame.arbitration_id in self._own_ids and not frame.is_extended_id:
            return  # ours (or another host's commands), seen on a bus that echoes them
        try:
            name, signals = agilex.database().decode(frame)
        except CanFrameError as exc:
            self.errors[exc.kind] += 1
            return
        self.frames[name] += 1
        handler = self._handlers.get(name)
        if handler is not None:
            with self.lock:
                handler(name, signals, frame.timestamp)

    def _on_system_state(self, _name, s, _t) -> None:
        self.vehicle_state, self.control_mode = int(s["VehicleState"]), int(s["ControlMode"])
        self.battery_v, self.error_code = s["BatteryVoltage"], int(s["ErrorCode"])
        self.state.estop = self.vehicle_state == agilex.ESTOP
        # Motion only in CAN command mode of a base in its normal state: never fight the radio.
        self.shaper.vehicle_stopped = self.vehicle_state != agilex.NORMAL or self.control_mode != agilex.CAN_COMMAND
        if self.control_mode == agilex.STANDBY:
            self.request_can_mode()
        self._log_new_faults()

    def _on_motion_state(self, _name, s, _t) -> None:
        v, omega = s["LinearVelocity"], s["AngularVelocity"]
        self.state.wheel_speeds = self.vehicle.wheel_speeds(v, omega)
        if not self.vehicle.has("imu"):
            self.state.gyro = (0.0, 0.0, omega)  # the base's own yaw rate stands in for a gyro

    def _on_odometry(self, _name, s, stamp: float) -> None:
        self.wheel_counts((round(s["LeftWheel"] * self.COUNTS_PER_M), round(s["RightWheel"] * self.COUNTS_PER_M)),
                          stamp)

    def _on_actuator_hs(self, name: str, s, _t) -> None:
        motor = int(name.rsplit("_", 1)[1]) - 1
        self.motor_currents[motor] = s["Current"]
        if motor == agilex.MOTORS - 1:  # the cycle's last: judge the stall on all four
            peak = max(abs(c) for c in self.motor_currents)
            self.state.currents = (peak, peak)
            speed = max(abs(w) for w in self.state.wheel_speeds)
            for hazard in self.hazards.currents(peak, peak, self.pose.pose, self.now(), speed):
                self.out.hazard(hazard)

    def _on_actuator_ls(self, name: str, s, _t) -> None:
        self.driver_states[int(name.rsplit("_", 1)[1]) - 1] = int(s["DriverState"])

    def _log_new_faults(self) -> None:
        faults = set(self.faults())
        for fault in sorted(faults - self._reported):
            log.warning("base reports %s", fault)
        self._reported = faults

    def faults(self) -> list[str]:
        """The base's faults now: its error bits and each motor driver's fault bits."""
        faults = agilex.error_names(self.error_code)
        for motor, state in enumerate(self.driver_states, 1):
            faults += [f"motor{motor}_{fault}" for fault in agilex.driver_faults(state)]
        return faults

    # --- commands to the base ------------------------------------------------------------

    def start(self) -> None:
        """Ask the base for CAN command mode (it powers up in standby)."""
        with self.lock:
            self.request_can_mode()

    def request_can_mode(self) -> None:
        self.mode_requests += 1
        self.bus.send(agilex.database().encode("CONTROL_MODE_CONFIG", {"Mode": agilex.CAN_COMMAND},
                                               timestamp=self.now()))

    def drive_frame(self, left: float, right: float, enable: bool, now: float) -> can.Message:
        v, omega = self.vehicle.twist(left, right) if enable else (0.0, 0.0)
        return agilex.database().encode("MOTION_COMMAND", {"LinearVelocity": v, "AngularVelocity": omega},
                                        timestamp=now)

    def status(self) -> dict[str, object]:
        values = super().status()
        with self.lock:
            values.update({
                "mode": agilex.CONTROL_MODES.get(self.control_mode, "unknown") if self.control_mode is not None
                else "unknown",
                "vehicle_state": agilex.VEHICLE_STATES.get(self.vehicle_state, "unknown")
                if self.vehicle_state is not None else "unknown",
                "battery_v": None if self.battery_v is None else float(self.battery_v),
                "base_faults": ",".join(self.faults()) or "none",
                "can_mode_requests": int(self.mode_requests),
                "motor_currents_a": ",".join(f"{c:.1f}" for c in self.motor_currents),
            })
        return values
