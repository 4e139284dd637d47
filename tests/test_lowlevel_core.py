"""The low-level logic on python-can's in-process ``virtual`` bus: the test
plays the vehicle. The same code path runs on socketcan and on the zenoh bus."""

from __future__ import annotations

import math

import can
import numpy as np
import pytest

from lagr.vehicle import can_db
from lagr.vehicle.vehicle_profile import load_vehicle
from lowlevel.commands import CommandLimits, CommandRejected, CommandShaper
from lowlevel.core import LowLevelCore, Outputs
from lowlevel.hazards import BUMPER, WHEEL_SLIP, HazardDetector
from lowlevel.pose import PoseFilter
from tests.helpers.virtual_can import FakeTime, virtual_bus_pair

LAGR = load_vehicle("lagr")


@pytest.fixture
def buses():
    with virtual_bus_pair() as pair:
        yield pair


def drive_frames(bus: can.BusABC) -> list[dict]:
    out = []
    while (frame := bus.recv(0.05)) is not None:
        name, signals = can_db.decode(frame)
        if name == "DRIVE_CMD":
            out.append(signals)
    return out


def status_frame(bumper=0, estop=0, mode=0, counter=0):
    return can_db.encode("VEHICLE_STATUS", {"Bumper": bumper, "EStop": estop, "Mode": mode, "Counter": counter})


def test_commands_become_drive_frames_and_the_watchdog_zeroes_them(buses):
    host_bus, vehicle_bus = buses
    clock = FakeTime()
    core = LowLevelCore(host_bus, clock)
    for i in range(50):  # commands at 10 Hz, drive frames at 50 Hz
        if i % 5 == 0:
            assert core.command(0.5, 0.0, clock.t)
        clock.t += 0.02
        core.tick()
    frames = drive_frames(vehicle_bus)
    assert frames[-1]["Enable"] == 1
    assert frames[-1]["LeftSpeed"] == pytest.approx(0.5, abs=0.002)
    counters = [f["Counter"] for f in frames]
    assert all((b - a) % 16 == 1 for a, b in zip(counters, counters[1:], strict=False))
    for _ in range(14):  # the command source dies: 280 ms of silence
        clock.t += 0.02
        core.tick()
    frames = drive_frames(vehicle_bus)
    assert frames[-1]["LeftSpeed"] == 0 and frames[-1]["Enable"] == 0
    assert core.shaper.watchdog_trips == 1


def test_acceleration_limit_and_clamping(buses):
    host_bus, vehicle_bus = buses
    clock = FakeTime()
    core = LowLevelCore(host_bus, clock)
    speeds = []
    for _ in range(10):
        core.command(3.0, 0.0, clock.t)  # beyond the 1.3 m/s top speed
        clock.t += 0.02
        core.tick()
    for frame in drive_frames(vehicle_bus):
        speeds.append(frame["LeftSpeed"])
    steps = [b - a for a, b in zip(speeds, speeds[1:], strict=False)]
    assert max(steps) <= 1.5 * 0.02 + 0.002, "acceleration limited to 1.5 m/s²"
    shaper = CommandShaper()
    shaper.accept(3.0, 0.0, 0.0, 0.0)
    assert shaper.target == pytest.approx((1.3, 1.3))
    shaper.accept(1.3, 2.0, 0.0, 0.0)
    left, right = shaper.target
    assert max(abs(left), abs(right)) <= 1.3 + 1e-9 and right > left


def test_a_command_right_after_a_frame_shows_in_the_frame_sent_on_its_arrival(buses):
    host_bus, vehicle_bus = buses
    clock = FakeTime()
    core = LowLevelCore(host_bus, clock)
    for _ in range(5):  # turning one way, ramping
        core.command(0.0, -1.0, clock.t)
        clock.t += 0.02
        core.tick()
    before = drive_frames(vehicle_bus)[-1]["LeftSpeed"]
    clock.t += 0.0001  # the opposite turn, 0.1 ms after the tick's frame
    core.command(0.0, 1.0, clock.t)
    after = drive_frames(vehicle_bus)[-1]["LeftSpeed"]
    assert after <= before - 0.001 + 1e-9, "the new command moves the wheels by a DBC step at once"


def test_in_lockstep_a_command_waits_for_the_next_tick(buses):
    host_bus, vehicle_bus = buses
    clock = FakeTime()
    core = LowLevelCore(host_bus, clock, send_at_once=False)
    core.tick()
    drive_frames(vehicle_bus)
    clock.t += 0.01
    assert core.command(0.5, 0.0, clock.t)
    assert drive_frames(vehicle_bus) == [], "no frame between ticks: the simulator would take it or not by chance"
    clock.t += 0.01
    core.tick()
    frames = drive_frames(vehicle_bus)
    assert len(frames) == 1 and frames[0]["LeftSpeed"] > 0 and frames[0]["Enable"] == 1


@pytest.mark.parametrize("v, omega, stamp, kind", [
    (float("nan"), 0.0, 100.0, "not_finite"),
    (0.5, float("inf"), 100.0, "not_finite"),
    (55.0, 0.0, 100.0, "absurd"),
    (0.5, 0.0, 90.0, "stale"),
    (0.5, 0.0, 150.0, "stale"),
])
def test_bad_commands_are_rejected_and_counted(buses, v, omega, stamp, kind):
    host_bus, _ = buses
    core = LowLevelCore(host_bus, FakeTime())
    assert not core.command(v, omega, stamp)
    assert core.commands_rejected[kind] == 1
    with pytest.raises(CommandRejected):
        CommandShaper().accept(v, omega, stamp, 100.0)


def test_watchdog_zeroes_after_120ms():
    shaper = CommandShaper(CommandLimits(max_accel=100.0))
    shaper.accept(1.0, 0.0, 10.0, 10.0)
    assert shaper.step(10.11, 0.02)[0] == pytest.approx(1.0)
    left, right, enable = shaper.step(10.13, 0.02)
    assert (left, right, enable) == (0.0, 0.0, False)
    assert shaper.watchdog_trips == 1


def test_bumper_reflex_answers_the_status_frame_at_once(buses):
    host_bus, vehicle_bus = buses
    clock = FakeTime()
    core = LowLevelCore(host_bus, clock)
    for _ in range(30):
        core.command(0.8, 0.0, clock.t)
        clock.t += 0.02
        core.tick()
    drive_frames(vehicle_bus)
    vehicle_bus.send(status_frame(bumper=1))
    core.on_frame(host_bus.recv(1.0))  # the reader thread's job; no tick in between
    reflex = drive_frames(vehicle_bus)
    assert len(reflex) == 1, "one DRIVE_CMD answers the bump at once"
    assert reflex[0]["LeftSpeed"] <= 0 and reflex[0]["RightSpeed"] <= 0
    core.command(0.8, 0.0, clock.t)  # the planner insists ...
    clock.t += 0.02
    core.tick()
    assert all(f["LeftSpeed"] <= 0 and f["RightSpeed"] <= 0 for f in drive_frames(vehicle_bus))
    core.command(-0.3, 0.0, clock.t)  # ... backing away is allowed
    for _ in range(20):
        clock.t += 0.02
        core.command(-0.3, 0.0, clock.t)
        core.tick()
    assert drive_frames(vehicle_bus)[-1]["LeftSpeed"] == pytest.approx(-0.3, abs=0.01)


def test_estop_and_radio_take_precedence(buses):
    host_bus, vehicle_bus = buses
    clock = FakeTime()
    core = LowLevelCore(host_bus, clock)
    core.on_frame(status_frame(estop=1, mode=can_db.MODES["STOPPED"]))
    core.command(0.8, 0.0, clock.t)
    clock.t += 0.02
    core.tick()
    frame = drive_frames(vehicle_bus)[-1]
    assert frame["Enable"] == 0 and frame["LeftSpeed"] == 0
    assert core.status()["estop"] is True and core.status()["mode"] == "STOPPED"
    core.on_frame(status_frame(mode=can_db.MODES["RC"], counter=1))
    assert core.status()["mode"] == "RC"


GARBAGE = [
    (can.Message(arbitration_id=0x555, data=bytes(8), is_extended_id=False), "unknown_id"),
    (can.Message(arbitration_id=0x201, data=bytes(3), is_extended_id=False), "wrong_dlc"),
    (can.Message(arbitration_id=0x203, data=bytes([0xFF, 0xFF, 0, 0, 0]), is_extended_id=False), "out_of_range"),
    (can.Message(arbitration_id=0x210, is_error_frame=True, dlc=0, data=b""), "wrong_dlc"),
]


def test_garbage_frames_are_dropped_and_counted_per_kind(buses):
    host_bus, _ = buses
    core = LowLevelCore(host_bus, FakeTime())
    for frame, _kind in GARBAGE:
        core.on_frame(frame)
    for counter in (0, 1):
        core.on_frame(status_frame(counter=counter))
    core.on_frame(status_frame(bumper=1, estop=1, counter=9))  # not of the stream: dropped, not obeyed
    assert core.status()["bumper"] is False and core.status()["estop"] is False
    core.on_frame(status_frame(counter=2))  # the stream goes on as if the stray frame had not been
    expected = {"unknown_id": 1, "wrong_dlc": 2, "out_of_range": 1, "counter_skip": 1}
    assert {k: core.errors[k] for k in expected} == expected
    assert core.frames["VEHICLE_STATUS"] == 3, "the frames of the stream still count"
    assert core.status_counters()["can_error_unknown_id"] == 1
    for counter in (4, 5, 6):  # 3 was lost: 4 is dropped, and the stream is back at 5
        core.on_frame(status_frame(bumper=1, counter=counter))
        assert core.status()["bumper"] is (counter != 4)
    assert core.errors["counter_skip"] == 2 and core.frames["VEHICLE_STATUS"] == 5


def test_pose_filter_dead_reckons_and_estimates_gyro_bias():
    f = PoseFilter()
    f.set_pose(0.0, 0.0, 0.0)
    bias, dt = 0.01, 0.02
    for i in range(3000):  # 60 s: straight, then a gentle circle
        rate = 0.0 if i < 1000 else 0.2
        f.predict(0.02, rate + bias, dt)
        f.observe_wheel_yaw_rate(rate + bias, rate)
    assert f.x[3] == pytest.approx(bias, abs=0.002)


def test_the_gyro_bias_update_in_scalars_is_the_general_kalman_update():
    rng = np.random.default_rng(3)
    for _ in range(20):
        scalar, general = PoseFilter(), PoseFilter()
        a = rng.normal(size=(6, 6))
        scalar.P, scalar.x = a @ a.T + np.eye(6) * 0.1, rng.normal(size=6)
        general.P, general.x = scalar.P.copy(), scalar.x.copy()
        scalar._calm = general._calm = scalar.params.calm_samples
        gyro, wheel = scalar.x[3] + 0.001, 0.0  # calm: the robot is not turning
        assert scalar.observe_wheel_yaw_rate(gyro, wheel)
        H = np.zeros((1, 6))
        H[0, 3] = 1.0
        general._update(np.array([gyro - wheel]), np.array([general.x[3]]), H,
                        np.array([[general.params.wheel_rate_noise ** 2]]), gate=None)
        np.testing.assert_allclose(scalar.x, general.x, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(scalar.P, general.P, rtol=1e-9, atol=1e-12)


def test_the_odometry_covariance_puts_x_y_and_yaw_where_nav_msgs_wants_them():
    f = PoseFilter()
    f.P = np.arange(36, dtype=float).reshape(6, 6)
    f.P = f.P + f.P.T + 1.0  # symmetric, no zero cell
    cov = f.odometry_covariance().reshape(6, 6)
    np.testing.assert_array_equal(cov[:2, :2], f.P[:2, :2])
    assert cov[0, 5] == cov[5, 0] == f.P[0, 2] and cov[1, 5] == cov[5, 1] == f.P[1, 2]
    assert cov[5, 5] == f.P[2, 2]
    assert cov[2, 2] == cov[3, 3] == cov[4, 4] == 1e-6
    assert np.count_nonzero(cov) == 12  # nothing else: z, roll and pitch are uncorrelated


def test_pose_filter_rejects_a_gps_outlier():
    f = PoseFilter()
    f.set_pose(0.0, 0.0, 0.0)
    assert f.observe_gps(0.3, -0.2)
    before = f.pose
    assert not f.observe_gps(40.0, 40.0)
    assert f.pose == before
    assert f.gps_rejected == 1


def test_pose_filter_aligns_heading_from_the_gps_track():
    f = PoseFilter()
    true_yaw = 1.0
    for i in range(60):  # 6 m straight at 1 m/s, GPS at 5 Hz
        f.predict(0.1, 0.0, 0.1)
        if i % 2 == 0:
            d = 0.1 * (i + 1)
            f.observe_gps(10 + d * math.cos(true_yaw), 5 + d * math.sin(true_yaw))
    assert f.heading_known
    assert abs(f.pose[2] - true_yaw) < 0.1


def _drive_with_biased_gps(f: PoseFilter, steps: int, start: int = 0, bias=(0.8, -0.6)) -> None:
    """Straight east at 1 m/s, GPS at 5 Hz reading the true position plus a steady bias."""
    for i in range(start, start + steps):
        f.predict(0.02, 0.0, 0.02)
        if i % 10 == 0:
            f.observe_gps(0.02 * (i + 1) + bias[0], bias[1])


def test_a_restored_pose_filter_carries_on_exactly_and_keeps_its_learnt_gps_bias():
    original = PoseFilter()
    original.set_pose(0.0, 0.0, 0.0)
    _drive_with_biased_gps(original, 1500)  # 30 s: the offset is learnt as GPS bias, not as position
    assert math.hypot(*(original.x[4:6] - (0.8, -0.6))) < 0.3
    restored = PoseFilter()
    restored.restore(original.snapshot())
    for f in (original, restored):
        _drive_with_biased_gps(f, 500, start=1500)
    assert restored.pose == pytest.approx(original.pose, abs=1e-9)
    assert restored.x[4:6] == pytest.approx(original.x[4:6], abs=1e-9)


@pytest.mark.parametrize("snapshot", [
    {"x": [0.0] * 3, "P": [[0.0] * 7] * 7},
    {"x": [0.0] * 7, "P": [[float("nan")] * 7] * 7},
    {"x": [0.0] * 7, "P": [[-1.0 if i == j else 0.0 for j in range(7)] for i in range(7)]},
    {"x": [0.0] * 7},
])
def test_a_broken_filter_snapshot_is_refused(snapshot):
    f = PoseFilter()
    with pytest.raises((ValueError, KeyError)):
        f.restore(snapshot)
    assert not f.initialised


def test_hazard_points():
    detector = HazardDetector()
    hits = detector.bumper(True, (1.0, 2.0, math.pi / 2), 10.0)
    assert len(hits) == 1 and hits[0].kind == BUMPER
    assert (hits[0].x, hits[0].y) == pytest.approx((1.0, 2.15))
    assert detector.bumper(True, (1.0, 2.0, 0.0), 10.1) == [], "held down is one hit"
    slips = []
    t = 0.0
    for i in range(60):  # wheels at 1 m/s, robot at 0.3 m/s
        t = i * 0.1
        detector.wheels(0.1, 0.0, 0.0, 0.1)
        if i % 2 == 0:
            slips += detector.gps(0.03 * i, 0.0, (0.03 * i, 0.0, 0.0), t)
    assert slips and slips[0].kind == WHEEL_SLIP


def test_a_mild_slip_shows_over_the_long_window_and_an_arc_is_no_slip():
    # mud_field's mud at 0.8 m/s: the robot makes 56 % of the wheels' travel, too little
    # discrepancy for the 3 s window's GPS margin; the pose follows the wheels
    mild, arc = HazardDetector(), HazardDetector()
    found, seen_short, on_arc = [], [], []
    for i in range(100):  # 10 s, GPS at 5 Hz
        t = i * 0.1
        mild.wheels(0.08, 0.0, 0.0, 0.1)
        heading = 0.5 * t  # 0.8 m/s round a 1.6 m radius: wheels, pose and GPS agree
        arc.wheels(0.08, 0.5, 0.5, 0.1)
        if i % 2 == 0:
            found += mild.gps(0.045 * i, 0.0, (0.08 * i, 0.0, 0.0), t)
            if t < 5.5:
                seen_short += list(found)
            x, y = 1.6 * math.sin(heading), 1.6 * (1 - math.cos(heading))
            on_arc += arc.gps(x, y, (x, y, heading), t)
    assert not seen_short, "over 3 s the mild slip hides in the GPS margin"
    assert found and found[0].kind == WHEEL_SLIP, "over 6 s it shows"
    assert mild.unexplained_m > 1.0
    assert not on_arc, "a circle's chord is shorter than its wheels' travel, but no slip"


def _encoders(left_m: float, right_m: float) -> can.Message:
    return can_db.encode("ENCODERS", {"LeftTicks": round(left_m * can_db.ENCODER_TICKS_PER_M),
                                      "RightTicks": round(right_m * can_db.ENCODER_TICKS_PER_M)})


def test_a_stray_encoder_frame_loses_no_travel_and_counts_that_really_restarted_are_followed(buses):
    """ENCODERS has no rolling counter: a frame of foreign counts is dropped and the next real one
    measures from the last good counts; counts that jump and then go on from there are taken up."""
    host_bus, _ = buses
    straight, strayed = LowLevelCore(host_bus, FakeTime()), LowLevelCore(host_bus, FakeTime())
    for core in (straight, strayed):
        core.on_frame(_encoders(5.0, 5.0))
    strayed.on_frame(_encoders(-800.0, 900.0))  # what a fuzzer or a misaddressed node sends
    for step in range(1, 6):
        for core in (straight, strayed):
            core.on_frame(_encoders(5.0 + 0.01 * step, 5.0 + 0.01 * step))
    assert strayed.errors["encoder_jump"] == 1
    assert strayed.pose.pose[0] == pytest.approx(straight.pose.pose[0], abs=1e-9) == pytest.approx(0.05, abs=1e-6)
    # the vehicle's counts start again at zero (its controller reset): one frame held, then followed
    strayed.on_frame(_encoders(0.0, 0.0))
    x = strayed.pose.pose[0]
    strayed.on_frame(_encoders(0.01, 0.01))
    strayed.on_frame(_encoders(0.02, 0.02))
    assert strayed.errors["encoder_jump"] == 2
    assert strayed.pose.pose[0] == pytest.approx(x + 0.02, abs=1e-6), "travel from the new counts on"


def test_a_resumed_host_learns_from_the_encoders_how_the_robot_moved_and_turned_while_it_was_down(buses):
    host_bus, _ = buses
    before = LowLevelCore(host_bus, FakeTime(), initial_pose=(1.0, 2.0, 0.0))
    before.on_frame(_encoders(10.0, 10.0))
    _pose, snapshot, ticks = before.saved_state()
    assert ticks == (20000, 20000)
    # down: the vehicle coasts 0.3 m and turns left (right wheel 0.1 m further) before it stops
    after = LowLevelCore(host_bus, FakeTime())
    after.resume(snapshot, ticks)
    after.on_frame(_encoders(10.25, 10.35))
    x, y, yaw = after.pose.pose
    turn = 0.1 / LAGR.track_m
    assert yaw == pytest.approx(turn, abs=1e-6)
    assert (x, y) == pytest.approx((1.0 + 0.3 * math.cos(turn / 2), 2.0 + 0.3 * math.sin(turn / 2)), abs=1e-3)
    assert math.sqrt(after.pose.P[2, 2]) > 0.4 * turn, "the wheels' turn over an unseen stretch is uncertain"
    after.on_frame(_encoders(10.27, 10.37))
    assert after.pose.pose[0] > x, "then it carries on from the frames as usual"


def test_a_resumed_host_without_counts_or_with_counts_that_restarted_widens_the_pose_instead(buses):
    host_bus, _ = buses
    before = LowLevelCore(host_bus, FakeTime(), initial_pose=(1.0, 2.0, 0.0))
    before.on_frame(_encoders(10.0, 10.0))
    _pose, snapshot, ticks = before.saved_state()
    for resumed_ticks, first_frame in ((None, _encoders(0.0, 0.0)), (ticks, _encoders(0.0, 0.0))):
        after = LowLevelCore(host_bus, FakeTime())
        after.resume(snapshot, resumed_ticks)
        after.on_frame(first_frame)  # the vehicle's counts began again at zero
        assert after.pose.pose == pytest.approx((1.0, 2.0, 0.0), abs=1e-9)
        assert math.sqrt(after.pose.P[0, 0]) >= 0.3 and math.sqrt(after.pose.P[2, 2]) >= 0.4


def test_a_resumed_host_holds_its_odometry_back_until_the_encoders_bring_the_pose_up_to_date(buses):
    host_bus, _ = buses
    clock = FakeTime()
    before = LowLevelCore(host_bus, clock, initial_pose=(1.0, 2.0, 0.0))
    before.on_frame(_encoders(10.0, 10.0))
    _pose, snapshot, ticks = before.saved_state()
    published = []
    after = LowLevelCore(host_bus, clock, Outputs(odom=lambda t, pose: published.append(pose.pose)))
    after.resume(snapshot, ticks)
    after.tick()
    assert published == [], "the pose from before the outage is not news"
    after.on_frame(_encoders(10.3, 10.3))
    after.tick()
    assert published and published[-1][0] == pytest.approx(1.3, abs=1e-3)
    silent = LowLevelCore(host_bus, clock, Outputs(odom=lambda t, pose: published.append(pose.pose)))
    silent.resume(snapshot, ticks)
    clock.t += 0.6
    published.clear()
    silent.tick()
    assert published, "a vehicle that sends no encoder frames does not silence the pose for good"


def test_after_a_slip_the_gps_fixes_move_the_pose_back_rather_than_learn_a_bias(buses):
    """Mud: the wheels spin twice as far as the robot goes for 6 s. Slip is found only
    after a 3 s window of it, its over-travel already in the pose; the fixes must then
    pull the position back (in the mud world a metre of it stayed for two minutes)."""
    from lagr.vehicle import geo

    host_bus, _ = buses
    clock = FakeTime()
    datum = (33.7756, -84.3963)
    core = LowLevelCore(host_bus, clock, datum=datum, initial_pose=(0.0, 0.0, 0.0))
    truth = wheels = 0.0
    errors = []
    for i in range(50 * 20):  # 20 s at 50 Hz; GPS at 5 Hz
        slipping = 100 <= i < 400
        truth += 0.02 * (0.3 if slipping else 0.5)
        wheels += 0.02 * (1.0 if slipping else 0.5)
        clock.t += 0.02
        frame = _encoders(wheels, wheels)
        frame.timestamp = clock.t
        core.on_frame(frame)
        if i % 10 == 0:
            lat, lon = geo.enu_to_latlon(truth, 0.0, *datum)
            core.on_frame(can_db.encode("GPS_POSITION", {"Latitude": lat, "Longitude": lon}))
        errors.append(abs(core.pose.pose[0] - truth))
    assert core.hazards.counts[WHEEL_SLIP] >= 1, "the slip was found"
    # without the widening: 1.1 m at 4 s and 0.37 m left at the end, taken for GPS bias
    assert max(errors[200:]) < 0.6, f"{max(errors[200:]):.2f} m off after the slip was found"
    assert errors[-1] < 0.3, f"{errors[-1]:.2f} m off at the end"


def _drive_through_mud(core: LowLevelCore, clock: FakeTime, datum: tuple[float, float],
                       receiver_bias_m: float, seconds: float = 30.0) -> list[float]:
    """Mud at 0.8 m/s: for 6 s the robot makes 65 % of the wheels' travel, mild enough that
    only the 6 s window finds it (as in mud_field, seed 2); the receiver reads ``receiver_bias_m`` east of
    the truth, with 0.3 m of white noise. Returns the position error at every encoder frame."""
    from lagr.vehicle import geo

    rng = np.random.default_rng(3)
    truth = wheels = 0.0
    errors = []
    for i in range(int(50 * seconds)):
        in_mud = 250 <= i < 550
        wheels += 0.02 * 0.8
        truth += 0.02 * 0.8 * (0.65 if in_mud else 1.0)
        clock.t += 0.02
        frame = _encoders(wheels, wheels)
        frame.timestamp = clock.t
        core.on_frame(frame)
        if i % 10 == 0:
            gx, gy = truth + receiver_bias_m + rng.normal(0, 0.3), rng.normal(0, 0.3)
            lat, lon = geo.enu_to_latlon(gx, gy, *datum)
            core.on_frame(can_db.encode("GPS_POSITION", {"Latitude": lat, "Longitude": lon}))
        errors.append(math.hypot(core.pose.pose[0] - truth, core.pose.pose[1]))
    return errors


def test_the_bias_an_unseen_slip_taught_the_filter_is_taken_back_when_the_slip_is_found(buses):
    """Until slip is found the pose runs ahead of the fixes and the filter takes the difference
    for the receiver's bias. mud_field seed 2: 0.8 m of it held the pose a metre off for the
    rest of the run, and the robot stopped 1.01 m short of the goal believing it had arrived."""
    host_bus, _ = buses
    datum = (33.7756, -84.3963)
    clock = FakeTime()
    core = LowLevelCore(host_bus, clock, datum=datum, initial_pose=(0.0, 0.0, 0.0))
    errors = _drive_through_mud(core, clock, datum, receiver_bias_m=-0.3)
    assert core.hazards.counts[WHEEL_SLIP] >= 1, "the slip was found"
    assert max(errors[:250]) < 0.3, "before the mud the pose is good"
    after = errors[50 * 14:]  # from 3 s after the mud
    # without taking the bias back: 0.49 m at worst, and a bias of -0.61 m
    assert max(after) < 0.35, f"{max(after):.2f} m off after the slip was found"
    assert abs(core.pose.x[4] - -0.3) < 0.15, f"the receiver's bias is its own, not {core.pose.x[4]:.2f} m"


class _BrokenBus(can.BusABC):
    """A bus whose receive fails, as a socketcan interface does when it goes down."""

    def __init__(self) -> None:
        super().__init__(channel="broken")

    def _recv_internal(self, timeout):
        raise can.CanOperationError("the interface went down")

    def send(self, msg, timeout=None) -> None:
        pass


def test_the_host_reads_a_bus_without_drain_at_its_tick_and_counts_a_failed_receive(buses):
    from lowlevel.host import LowLevel

    host_bus, vehicle_bus = buses
    host = LowLevel(LowLevel.build_parser().parse_args(["--can-interface", "virtual"]))
    host.bus, host.core = host_bus, LowLevelCore(host_bus, FakeTime())
    assert not hasattr(host_bus, "drain"), "python-can's own buses are read with recv(0)"
    for counter in range(3):
        vehicle_bus.send(can_db.encode("WHEEL_SPEEDS", {"LeftSpeed": 0.1, "RightSpeed": 0.1, "Counter": counter}))
    vehicle_bus.send(can.Message(arbitration_id=0x7FF, data=bytes(8), is_extended_id=False))
    host._read_frames()
    assert host.core.frames["WHEEL_SPEEDS"] == 3 and host.core.errors["unknown_id"] == 1
    assert host_bus.recv(0) is None, "the tick took every waiting frame"
    host.bus = _BrokenBus()
    host._read_frames()
    assert host.counters["bus_errors"] == 1


def test_a_handler_for_a_message_the_database_does_not_define_fails_at_once():
    from lowlevel.core import dispatch_table

    handlers = {"WHEEL_SPEEDS": print, "WHEEL_SPEED": print}  # as if the DBC had renamed a message
    with pytest.raises(ValueError, match="does not define: WHEEL_SPEED$"):
        dispatch_table(handlers, can_db.message_names())
    assert set(dispatch_table({"WHEEL_SPEEDS": print}, can_db.message_names())) == {"WHEEL_SPEEDS"}
