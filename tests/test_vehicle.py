"""Vehicle physics (pymunk): speeds follow commands, obstacles stall the
drive with slip and high currents and close the bumper, mud slips."""

from __future__ import annotations

import math

import pytest

from lagr.vehicle.vehicle_profile import load_vehicle
from sim_bridge.vehicle import Vehicle
from sim_bridge.world import parse_world
from tests.helpers.worlds import world_yaml

LAGR = load_vehicle("lagr")

WORLD = world_yaml("t", ["{kind: log, from: [4.0, -3.0], to: [4.0, 3.0], radius: 0.2}"], half_size=30.0,
                   goal=(20.0, 0.0), zones=["{kind: mud, polygon: [[-25, -10], [-5, -10], [-5, 10], [-25, 10]]}"])
DT = 0.005


def drive(vehicle: Vehicle, left: float, right: float, seconds: float) -> None:
    vehicle.set_wheel_targets(left, right)
    for _ in range(int(round(seconds / DT))):
        vehicle.step(DT)


@pytest.fixture
def vehicle():
    return Vehicle(parse_world(WORLD))


def test_straight_drive_matches_command(vehicle):
    drive(vehicle, 1.0, 1.0, 2.0)
    v, lateral = vehicle.velocity_body()
    assert v == pytest.approx(1.0, abs=0.02)
    assert abs(lateral) < 0.01
    assert abs(vehicle.pose[1]) < 0.01 and abs(vehicle.pose[2]) < 0.01
    assert not vehicle.in_contact and vehicle.collisions == 0


def test_turn_in_place_matches_command(vehicle):
    drive(vehicle, -0.5, 0.5, 2.0)
    assert vehicle.yaw_rate == pytest.approx(1.0 / LAGR.track_m, rel=0.03)
    x, y, _ = vehicle.pose
    assert math.hypot(x, y) < 0.08, "turning in place pivots about base_link"


def test_top_speed_is_enforced(vehicle):
    drive(vehicle, 5.0, 5.0, 2.0)
    assert vehicle.velocity_body()[0] == pytest.approx(LAGR.top_speed_mps, abs=0.03)


def test_driving_into_a_log_stalls_slips_and_bumps(vehicle):
    drive(vehicle, 0.8, 0.8, 2.0)
    cruise_current = vehicle.left.current(vehicle.params)
    drive(vehicle, 0.8, 0.8, 4.0)
    x, _, _ = vehicle.pose
    assert x == pytest.approx(4.0 - 0.2 - LAGR.front_m, abs=0.05), "stopped with the front at the log"
    assert abs(vehicle.velocity_body()[0]) < 0.02
    assert vehicle.left.speed > 0.5, "the wheels keep turning: slip"
    assert vehicle.left.current(vehicle.params) > 4 * cruise_current
    assert vehicle.bumper and vehicle.in_contact and vehicle.collisions == 1
    drive(vehicle, -0.5, -0.5, 1.0)
    assert not vehicle.bumper and not vehicle.in_contact, "backing away opens the bumper"


def test_tail_contact_is_a_collision_but_not_a_bump(vehicle):
    vehicle.body.angle = math.pi  # tail toward the log... drive backwards into it
    vehicle.body.position = (3.0, 0.0)
    drive(vehicle, 0.0, 0.0, 0.1)
    vehicle.body.angle = 0.0
    vehicle.body.position = (4.0 + 0.2 + LAGR.rear_m + 0.3, 0.0)
    drive(vehicle, -0.6, -0.6, 3.0)
    assert vehicle.in_contact and vehicle.collisions >= 1
    assert not vehicle.bumper


def test_mud_slips(vehicle):
    vehicle.body.angle = math.pi  # face west, into the mud
    drive(vehicle, 1.0, 1.0, 8.0)
    assert vehicle.ground_kind() == "mud"
    ground = vehicle.velocity_body()[0]
    assert vehicle.left.speed > 0.9
    assert ground < 0.7 * vehicle.left.speed, "wheels turn faster than the robot moves"


def test_non_finite_targets_stop(vehicle):
    vehicle.set_wheel_targets(float("nan"), float("inf"))
    assert vehicle.left.target == 0.0 and vehicle.right.target == 0.0
