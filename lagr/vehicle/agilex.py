"""The AgileX UGV CAN protocol, version 2 (Scout 2.0, Scout Mini, Bunker): what both sides of its bus share.

The frames are declared in ``lagr/vehicle/vehicles/agilex_v2.dbc`` (big-endian
signals, standard ids, DLC 8), read with cantools through
:class:`lagr.vehicle.can_db.CanDatabase`. This module names what the frames' numbers
mean, as the vendor's SDK (``agilexrobotics/ugv_sdk``, ``src/protocol_v2``)
reads them: the control and vehicle states of 0x211, its error bits, the
motor drivers' state bits of 0x261..0x264, and the base's timing.

A base powers up in standby and obeys only 0x421 until it is put in CAN
command mode; the radio transmitter, when on, has authority over everything
else; with no 0x111 for 500 ms the base stops on its own.
"""

from __future__ import annotations

from functools import cache
from importlib import resources

from lagr.vehicle.can_db import CanDatabase, load

COMMAND_PERIOD_S = 0.02  # the SDK's 50 Hz for 0x111
PROTECTION_S = 0.5  # the base's own watchdog: no 0x111 for this long and it stops
STATE_PERIOD_S = 0.1  # 0x211
FEEDBACK_PERIOD_S = 0.02  # 0x221, 0x251..0x264, 0x311

# 0x211 byte 1 (control mode) and 0x421 byte 0 (the mode asked for)
STANDBY, CAN_COMMAND, UART, REMOTE_CONTROL = 0, 1, 2, 3
CONTROL_MODES = {STANDBY: "standby", CAN_COMMAND: "can", UART: "uart", REMOTE_CONTROL: "rc"}
# 0x211 byte 0
NORMAL, ESTOP, EXCEPTION = 0, 1, 2
VEHICLE_STATES = {NORMAL: "normal", ESTOP: "estop", EXCEPTION: "exception"}

# 0x211 bytes 4-5, as the SDK reads them (agilex_message.h, SYSTEM_ERROR_*_MASK)
ERROR_BITS = {
    0x0001: "battery_fault",
    0x0002: "battery_warning",
    0x0004: "rc_signal_lost",
    0x0008: "motor1_comm",
    0x0010: "motor2_comm",
    0x0020: "motor3_comm",
    0x0040: "motor4_comm",
    0x0080: "steering_encoder",
    0x0100: "motor_driver",
    0x0200: "high_level_comm",
}
# 0x261..0x264 byte 5 (DRIVER_STATE_*_MASK); "enabled" is a state, not a fault
DRIVER_STATE_BITS = {
    0x01: "low_supply_voltage",
    0x02: "motor_over_temperature",
    0x04: "overload",
    0x08: "driver_over_temperature",
    0x10: "sensor_fault",
    0x20: "driver_fault",
    0x40: "enabled",
    0x80: "reset",
}
MOTORS = 4


def error_names(code: int) -> list[str]:
    """The faults of a 0x211 error code; a bit the SDK does not name is a fault named by its bit."""
    return [ERROR_BITS.get(1 << bit, f"error_bit{bit}") for bit in range(16) if code & (1 << bit)]


def driver_faults(state: int) -> list[str]:
    """The faults among a motor driver's state bits (``enabled`` is not one)."""
    return [DRIVER_STATE_BITS[1 << bit] for bit in range(8) if state & (1 << bit) and (1 << bit) != 0x40]


@cache
def database() -> CanDatabase:
    return load(str(resources.files("lagr.vehicle") / "vehicles" / "agilex_v2.dbc"))
