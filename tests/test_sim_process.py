"""The simulator as its own process over Zenoh: commanded over CAN it
drives; its watchdog stops it; lock-step waits for a slow participant and
names and drops a dead one; the same seed gives the same trajectory."""

from __future__ import annotations

import math
import re
import subprocess
import sys
import time

import pytest

from deploy.processes import Child, python_module
from lagr.wire import messages
from lagr.wire.keys import Keys
from tests.helpers.driver import Driver, TruthRecorder

KEYS = Keys()


def sim(router: str, *args: str) -> Child:
    child = Child(python_module("sim_bridge", "--connect", router, "--no-cameras", *args), name="sim")
    child.wait_for_line("started", 30)
    return child


@pytest.fixture
def truth(client):
    recorder = TruthRecorder(client())
    yield recorder
    recorder.close()


@pytest.mark.scenario
def test_can_commands_drive_and_turn_the_vehicle(router, truth):
    def schedule(t):
        return (0.6, 0.6) if t < 3.0 else (-0.3, 0.3)

    child = sim(router, "--lockstep", "--expect", "test/driver", "--duration", "5")
    driver = Driver(router, schedule)
    try:
        truth.wait_until(4.9)
    finally:
        driver.close()
        child.stop()
    straight = truth.at(2.5)
    assert straight.v == pytest.approx(0.6, abs=0.03)
    assert abs(straight.y) < 0.05 and abs(straight.yaw) < 0.03
    turning = truth.at(4.5)
    assert turning.omega == pytest.approx(0.6 / 0.52, rel=0.05)


@pytest.mark.scenario
def test_watchdog_stops_the_vehicle_within_half_a_second(router, truth):
    child = sim(router, "--lockstep", "--expect", "test/driver", "--duration", "4")
    driver = Driver(router, lambda t: (0.8, 0.8) if t < 2.0 else None)  # the command source dies at t = 2
    try:
        truth.wait_until(3.9)
    finally:
        driver.close()
        child.stop()
    assert truth.at(1.9).v == pytest.approx(0.8, abs=0.05)
    stopped = [m for m in truth.states if messages.seconds(m.header.stamp) > 2.0 and m.watchdog_fault]
    assert stopped, "the watchdog fault must be raised"
    fault_time = messages.seconds(stopped[0].header.stamp)
    assert 2.08 < fault_time <= 2.16, f"watchdog after {fault_time - 2.0:.2f} s"
    still = [m for m in truth.states if messages.seconds(m.header.stamp) > 2.0 and abs(m.v) < 0.05]
    assert still and messages.seconds(still[0].header.stamp) <= 2.5, "stopped within 0.5 s of the last command"
    assert abs(truth.at(3.5).v) < 0.02, "and the vehicle has stopped"


@pytest.mark.scenario
def test_lockstep_waits_for_a_slow_participant(router, truth):
    child = sim(router, "--lockstep", "--expect", "test/slow", "--duration", "1.0")
    driver = Driver(router, lambda t: (0.5, 0.5), name="test/slow", ack_delay_s=0.015)
    start = time.monotonic()
    try:
        truth.wait_until(0.98)
        elapsed = time.monotonic() - start
    finally:
        driver.close()
        child.stop()
    # The driver needs every 50 Hz tick of its loop, and the sim waits at each of them.
    assert elapsed > Driver.rate_hz * 0.015, f"1 s of sim time took only {elapsed:.2f} s: the sim did not wait"
    assert "dropping" not in child.text()


@pytest.mark.scenario
def test_lockstep_names_and_drops_a_dead_participant(router, client, truth):
    session = client()
    token = session.liveliness().declare_token(KEYS.lockstep_member("test/dead"))  # joins, never answers
    child = sim(router, "--lockstep", "--expect", "test/dead", "--drop-after", "1.0", "--duration", "0.5")
    try:
        assert child.proc.wait(timeout=30) == 0
    finally:
        child.stop()
        token.undeclare()
    text = child.text()
    assert "waiting for test/dead" in text or "test/dead has not answered" in text
    assert "dropping it" in text
    assert "reached --duration" in text
    # the end-of-run account names who held the ticks up, how often, how long and at which phase
    held = re.search(r"waited [\d.]+ s wall for answers \(test/dead ([\d.]+) s \((\d+) waits, "
                     r"median ([\d.]+) ms, [\d.]+ s at x\.x\d\)", text)
    assert held, text[-2000:]
    assert float(held[1]) >= 0.9 and int(held[2]) >= 1 and float(held[3]) >= 900


def _trajectory(router, truth_states_factory, seed):
    def schedule(t):
        return (0.7, 0.7) if t < 2 else (0.2, 0.7) if t < 4 else (0.8, 0.5)

    recorder = truth_states_factory()
    child = sim(router, "--lockstep", "--expect", "test/driver", "--duration", "6", "--seed", str(seed))
    driver = Driver(router, schedule)
    try:
        recorder.wait_until(5.95)
    finally:
        driver.close()
        child.stop()
        recorder.close()
    return {round(messages.seconds(m.header.stamp), 2): (m.x, m.y, m.yaw) for m in recorder.states}


@pytest.mark.scenario
def test_same_seed_reproduces_the_trajectory_on_a_busy_machine(router, client):
    session = client()
    first = _trajectory(router, lambda: TruthRecorder(session), 5)
    # the second run competes with two processes that burn a core each
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        second = _trajectory(router, lambda: TruthRecorder(session), 5)
    finally:
        for burner in burners:
            burner.kill()
            burner.wait()
    common = sorted(set(first) & set(second))
    assert len(common) > 200
    worst = max(math.dist(first[t][:2], second[t][:2]) for t in common)
    assert worst < 0.02, f"trajectories differ by up to {worst:.3f} m"
    assert math.dist(first[common[-1]][:2], (0.0, 0.0)) > 2.0, "the robot actually drove"


@pytest.mark.scenario
def test_sim_publishes_clock_and_stereo_pairs(router, client, inbox):
    session = client()
    sub = session.declare_subscriber(KEYS.stereo("left"), lambda s: inbox.add(messages.decode_sample(
        s.payload.to_bytes(), str(s.encoding), "lagr_msgs/msg/StereoPair")))
    child = Child(python_module("sim_bridge", "--connect", router, "--world", "open_field", "--duration", "3"),
                  name="sim")
    try:
        inbox.wait_for(lambda items: len(items) >= 4, timeout=30)
    finally:
        child.stop()
        sub.undeclare()
    stamps = [messages.seconds(m.header.stamp) for m in inbox.items[:4]]
    gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
    assert all(g == pytest.approx(0.25, abs=0.011) for g in gaps), gaps
    pair = inbox.items[0]
    assert (pair.left.width, pair.left.height, pair.left.encoding) == (320, 240, "rgb8")
    assert pair.right_info.p[3] == pytest.approx(-pair.right_info.p[0] * pair.baseline_m)


@pytest.mark.scenario
def test_bad_world_is_one_clear_line(router):
    child = Child(python_module("sim_bridge", "--connect", router, "--world", "atlantis"), name="sim")
    assert child.proc.wait(timeout=30) == 2
    child.stop()
    assert "no world named 'atlantis'" in child.text()
    assert "Traceback" not in child.text()


@pytest.mark.scenario
def test_bad_camera_size_is_a_usage_error():
    child = Child(python_module("sim_bridge", "--camera-size", "4000x3000"), name="sim")
    assert child.proc.wait(timeout=30) == 2
    child.stop()
    assert "outside 64x48 .. 640x480" in child.text()




@pytest.mark.scenario
def test_a_can_sample_that_does_not_decode_is_counted_and_the_vehicle_carries_on(router, client, inbox):
    from lagr.vehicle.can_zenoh import ZenohBus
    from tests.helpers.status import status_values

    session = client()
    sub = session.declare_subscriber(KEYS.status("sim"), lambda s: inbox.add(status_values(s)))
    child = sim(router)
    bus = ZenohBus("vehicle", connect=router)
    try:
        bus._put(b"\x00\x01\x00\x00\xff\xff\xff\x7f", bus._batch_encoding)  # 2**31 - 1 frames that are not there
        bus._put(b"garbage", bus._frame_encoding)
        status = inbox.wait_for(lambda items: next((s for s in items if s.get("can_samples_malformed") == 2),
                                                   None), 15)
        assert child.proc.poll() is None, "the simulator keeps running"
        assert status["sim_time_s"] > 0
    finally:
        bus.shutdown()
        sub.undeclare()
        child.stop()
