"""The low-level host on an AgileX protocol-V2 base, over python-can's in-process ``virtual`` bus: the test
plays the base, with frames built from the vendor's manual and SDK, not from our encoder."""

from __future__ import annotations

import math

import can
import pytest

from lagr.vehicle import agilex
from lagr.vehicle.vehicle_profile import load_vehicle
from lowlevel.agilex_core import AgileXCore
from tests.helpers.virtual_can import FakeTime, virtual_bus_pair

SCOUT = load_vehicle("agilex_scout2")


@pytest.fixture
def base():
    with virtual_bus_pair("agx") as (host_bus, base_bus):
        clock = FakeTime()
        yield AgileXCore(host_bus, clock, vehicle=SCOUT, initial_pose=(0.0, 0.0, 0.0)), base_bus, clock


def frame(can_id: int, data: bytes | list[int], dlc: int | None = None) -> can.Message:
    return can.Message(arbitration_id=can_id, data=bytes(data), dlc=len(data) if dlc is None else dlc,
                       is_extended_id=False)


def system_state(vehicle_state=0, control_mode=1, volts_x10=260, error=0, count=0) -> can.Message:
    # 0x211 as the manual lays it out: big-endian voltage (0.1 V) and error code
    return frame(0x211, [vehicle_state, control_mode, volts_x10 >> 8, volts_x10 & 0xFF, error >> 8, error & 0xFF,
                         0, count])


def sent(bus: can.BusABC) -> list[can.Message]:
    out = []
    while (msg := bus.recv(0.02)) is not None:
        out.append(msg)
    return out


def motion_bytes(frames: list[can.Message]) -> list[bytes]:
    return [bytes(f.data) for f in frames if f.arbitration_id == 0x111]


def test_motion_frames_are_the_vendor_manual_s_examples(base):
    core, _, clock = base
    straight = core.drive_frame(*SCOUT.wheel_speeds(0.15, 0.0), True, clock.t)
    turning = core.drive_frame(*SCOUT.wheel_speeds(0.0, 0.05), True, clock.t)
    assert straight.arbitration_id == 0x111 and straight.dlc == 8 and not straight.is_extended_id
    assert bytes(straight.data) == bytes.fromhex("0096000000000000")
    assert bytes(turning.data) == bytes.fromhex("0000003200000000")
    assert bytes(core.drive_frame(0.3, 0.3, False, clock.t).data) == bytes(8), "not enabled: zero motion"


def test_the_host_puts_a_standby_base_in_can_mode_and_again_whenever_it_reports_standby(base):
    core, base_bus, _ = base
    core.start()
    first = sent(base_bus)
    assert [(f.arbitration_id, bytes(f.data)) for f in first] == [(0x421, bytes([1, 0, 0, 0, 0, 0, 0, 0]))]
    core.on_frame(system_state(control_mode=agilex.STANDBY))
    assert [f.arbitration_id for f in sent(base_bus)] == [0x421]
    core.on_frame(system_state(control_mode=agilex.CAN_COMMAND))
    assert sent(base_bus) == [], "in CAN mode nothing more is asked"
    assert core.status()["mode"] == "can" and core.status()["can_mode_requests"] == 2


def test_commands_drive_the_base_only_in_can_mode_and_never_against_the_radio_or_an_estop(base):
    core, base_bus, clock = base
    core.on_frame(system_state(control_mode=agilex.CAN_COMMAND))
    for _ in range(25):  # half a second of 50 Hz ticks, commands at 10 Hz
        core.command(0.5, 0.0, clock.t)
        core.tick()
        clock.t += 0.02
    moving = motion_bytes(sent(base_bus))
    assert int.from_bytes(moving[-1][0:2], "big", signed=True) == 500, "0.5 m/s is 500 mm/s, big-endian"
    for state, mode, name in ((agilex.NORMAL, agilex.REMOTE_CONTROL, "rc"), (agilex.ESTOP, agilex.CAN_COMMAND, "can")):
        core.on_frame(system_state(vehicle_state=state, control_mode=mode))
        core.command(0.5, 0.0, clock.t)
        core.tick()
        frames = motion_bytes(sent(base_bus))
        assert frames and all(f == bytes(8) for f in frames), f"{name}: zero motion, still sent"
        assert core.status()["mode"] == name
    assert core.status()["vehicle_state"] == "estop" and core.status()["estop"] is True


def test_no_command_for_120_ms_zeroes_the_motion_well_inside_the_base_s_500_ms(base):
    core, base_bus, clock = base
    core.on_frame(system_state())
    core.command(0.4, 0.0, clock.t)
    t0 = clock.t
    speeds = []
    while clock.t - t0 < 0.3:
        core.tick()
        speeds.append((clock.t - t0, int.from_bytes(motion_bytes(sent(base_bus))[-1][0:2], "big", signed=True)))
        clock.t += 0.02
    first_zero = next(t for t, mm_s in speeds if t > 0.05 and mm_s == 0)
    assert 0.1 <= first_zero <= 0.14 < agilex.PROTECTION_S


def test_odometry_and_the_base_s_yaw_rate_move_the_pose(base):
    core, _, clock = base
    for i in range(1, 51):  # one second: 0.5 m/s, turning at 0.2 rad/s
        travel_mm = [round(i * 10 - 0.2 * SCOUT.track_m / 2 * 20 * i), round(i * 10 + 0.2 * SCOUT.track_m / 2 * 20 * i)]
        odo = b"".join(v.to_bytes(4, "big", signed=True) for v in travel_mm)
        motion = (500).to_bytes(2, "big", signed=True) + (200).to_bytes(2, "big", signed=True) + bytes(4)
        clock.t += 0.02
        core.on_frame(can.Message(arbitration_id=0x221, data=motion, is_extended_id=False, timestamp=clock.t))
        core.on_frame(can.Message(arbitration_id=0x311, data=odo, is_extended_id=False, timestamp=clock.t))
    x, y, yaw = core.pose.pose
    assert x == pytest.approx(0.49, abs=0.03) and y == pytest.approx(0.05, abs=0.02)
    assert yaw == pytest.approx(0.2, abs=0.03)
    assert core.frames["ODOMETRY"] == 50 and core.frames["MOTION_STATE"] == 50


def test_battery_errors_driver_states_and_currents_reach_the_status(base):
    core, _, clock = base
    core.on_frame(system_state(volts_x10=243, error=0x0001 | 0x0004 | 0x8000))
    core.on_frame(frame(0x262, [0x00, 0xF0, 0x00, 0x28, 0x1E, 0x02 | 0x40, 0, 0]))  # motor 2: over-temperature
    for motor in range(4):
        current_x10 = 120 if motor == 2 else 15
        core.on_frame(frame(0x251 + motor, [0, 0, current_x10 >> 8, current_x10 & 0xFF, 0, 0, 0, 0]))
    status = core.status()
    assert status["battery_v"] == pytest.approx(24.3)
    assert status["base_faults"] == "battery_fault,rc_signal_lost,error_bit15,motor2_motor_over_temperature"
    assert status["motor_currents_a"] == "1.5,1.5,12.0,1.5"


def test_a_stalled_motor_is_the_current_hazard(base):
    core, _, clock = base
    hazards = []
    core.out.hazard = hazards.append
    for _ in range(60):  # 1.2 s of a motor at 40 A, the base standing
        for motor in range(4):
            amps_x10 = 400 if motor == 0 else 20
            core.on_frame(frame(0x251 + motor, [0, 0, amps_x10 >> 8, amps_x10 & 0xFF, 0, 0, 0, 0]))
        clock.t += 0.02
    assert len(hazards) >= 1 and hazards[0].magnitude == pytest.approx(40.0)


@pytest.mark.parametrize("bad, kind", [
    (frame(0x7AB, bytes(8)), "unknown_id"),
    (frame(0x211, bytes(6)), "wrong_dlc"),
    (can.Message(arbitration_id=0x311, data=bytes(8), is_remote_frame=True, is_extended_id=False), "wrong_dlc"),
    (frame(0x211, [0, 7, 0, 0, 0, 0, 0, 0]), "out_of_range"),  # control mode 7 is none of 0..3
    (frame(0x211, [9, 1, 0, 0, 0, 0, 0, 0]), "out_of_range"),  # vehicle state 9
    (frame(0x421, [1, 0, 0, 0, 0, 0, 0, 0]), None),  # a command of ours seen again: ignored, not an error
])
def test_frames_that_do_not_fit_the_protocol_are_dropped_and_counted_per_kind(base, bad, kind):
    core, _, _ = base
    core.on_frame(bad)
    assert dict(core.errors) == ({kind: 1} if kind else {})
    assert core.control_mode is None, "nothing of a dropped frame is used"
    assert math.isfinite(core.pose.pose[0])
