"""The simulator's AgileX base behaves as the vendor documents one: standby until enabled, the radio's
authority, the 500 ms communication protection, its units and byte order. The test plays the host on
python-can's ``virtual`` bus with frames laid out by hand from the manual."""

from __future__ import annotations

import can
import numpy as np
import pytest

from lagr.vehicle import agilex
from lagr.vehicle.vehicle_profile import load_vehicle
from sim_bridge.agilex_can import AgileXCanSide
from sim_bridge.sensors import Sensors
from sim_bridge.vehicle import Vehicle
from sim_bridge.world import parse_world
from tests.helpers.virtual_can import virtual_bus_pair
from tests.helpers.worlds import world_yaml

SCOUT = load_vehicle("agilex_scout2")
DT = 0.005


@pytest.fixture
def base():
    with virtual_bus_pair("agx-base") as (host, bus):
        world = parse_world(world_yaml("t", [], half_size=30.0, goal=(20.0, 0.0)), vehicle=SCOUT)
        vehicle = Vehicle(world, vehicle=SCOUT)
        yield AgileXCanSide(bus, vehicle, Sensors(world, vehicle, np.random.default_rng(0))), vehicle, host


def motion(linear_mm_s: int, angular_mrad_s: int = 0) -> can.Message:
    data = linear_mm_s.to_bytes(2, "big", signed=True) + angular_mrad_s.to_bytes(2, "big", signed=True) + bytes(4)
    return can.Message(arbitration_id=0x111, data=data, is_extended_id=False)


CAN_MODE = can.Message(arbitration_id=0x421, data=bytes([1, 0, 0, 0, 0, 0, 0, 0]), is_extended_id=False)


def run(side: AgileXCanSide, vehicle: Vehicle, seconds: float, command: can.Message | None, host: can.BusABC,
        every_s: float = 0.02) -> None:
    """Run the base for ``seconds`` of sim time, the host sending ``command`` every ``every_s``."""
    t0, next_command = vehicle.time, vehicle.time
    while vehicle.time - t0 < seconds - 1e-9:
        if command is not None and vehicle.time >= next_command - 1e-9:
            host.send(command)
            next_command += every_s
        side.poll(vehicle.time)
        side.apply(vehicle.time)
        vehicle.step(DT)
        side.send_due(vehicle.time)


def feedback(host: can.BusABC) -> dict[int, can.Message]:
    last = {}
    while (msg := host.recv(0)) is not None:
        last[msg.arbitration_id] = msg
    return last


def test_a_base_in_standby_ignores_motion_until_put_in_can_mode(base):
    side, vehicle, host = base
    run(side, vehicle, 1.0, motion(500), host)
    assert vehicle.velocity_body()[0] == pytest.approx(0.0, abs=1e-3) and side.commands == 0
    state = feedback(host)[0x211]
    assert state.data[1] == agilex.STANDBY and state.dlc == 8
    host.send(CAN_MODE)
    run(side, vehicle, 2.0, motion(500), host)
    assert vehicle.velocity_body()[0] == pytest.approx(0.5, abs=0.03)
    last = feedback(host)
    assert last[0x211].data[1] == agilex.CAN_COMMAND
    assert int.from_bytes(last[0x221].data[0:2], "big", signed=True) == pytest.approx(500, abs=30), "mm/s"
    assert int.from_bytes(last[0x311].data[0:4], "big", signed=True) > 500, "left travel, mm, big-endian"


def test_turning_follows_the_angular_velocity_in_thousandths_of_a_radian(base):
    side, vehicle, host = base
    host.send(CAN_MODE)
    run(side, vehicle, 2.0, motion(0, 300), host)
    assert vehicle.yaw_rate == pytest.approx(0.3, abs=0.03)
    assert int.from_bytes(feedback(host)[0x221].data[2:4], "big", signed=True) == pytest.approx(300, abs=30)


def test_the_base_stops_500_ms_after_the_last_motion_command(base):
    side, vehicle, host = base
    host.send(CAN_MODE)
    run(side, vehicle, 1.5, motion(800), host)
    run(side, vehicle, 0.45, None, host)
    assert vehicle.left.target > 0.7, "within 500 ms it drives on"
    run(side, vehicle, 0.1, None, host)
    assert vehicle.left.target == 0.0 and side.watchdog_fault
    error = feedback(host)[0x211].data
    assert (error[4] << 8 | error[5]) & 0x0200, "high-level communication error reported"


def test_the_radio_has_authority_and_leaves_the_base_in_standby(base):
    side, vehicle, host = base
    host.send(CAN_MODE)
    run(side, vehicle, 0.5, motion(500), host)
    side.rc_active, side.rc_speeds = True, (0.0, 0.0)
    run(side, vehicle, 1.0, motion(500), host)
    assert feedback(host)[0x211].data[1] == agilex.REMOTE_CONTROL
    assert vehicle.velocity_body()[0] == pytest.approx(0.0, abs=0.02), "the radio's sticks, not the host"
    host.send(CAN_MODE)  # refused while the radio is on
    run(side, vehicle, 0.1, None, host)
    side.rc_active = False
    commands = side.commands
    run(side, vehicle, 0.5, motion(500), host)
    assert feedback(host)[0x211].data[1] == agilex.STANDBY and side.commands == commands, \
        "radio off: standby again, motion ignored until the host enables CAN mode"


def test_an_estop_stops_the_base_whatever_comes(base):
    side, vehicle, host = base
    host.send(CAN_MODE)
    side.estop = True
    run(side, vehicle, 1.0, motion(500), host)
    assert vehicle.velocity_body()[0] == pytest.approx(0.0, abs=1e-3)
    assert feedback(host)[0x211].data[0] == agilex.ESTOP


def test_bad_frames_are_counted_and_change_nothing(base):
    side, vehicle, host = base
    host.send(can.Message(arbitration_id=0x421, data=bytes([7, 0, 0, 0, 0, 0, 0, 0]), is_extended_id=False))
    host.send(can.Message(arbitration_id=0x111, data=bytes(4), is_extended_id=False))
    run(side, vehicle, 0.1, None, host)
    assert dict(side.rejected) == {"out_of_range": 1, "wrong_dlc": 1} and side.control_mode == agilex.STANDBY
