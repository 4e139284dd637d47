"""The low-level host against the running simulator over Zenoh, each its own
process, in lock-step: commands move the vehicle, a dead command source
stops it within 150 ms, the bumper reflex holds, hazards land where they
happened, and the pose tracks the truth."""

from __future__ import annotations

import math
import sys
import threading

import can as python_can
import numpy as np
import pytest

from deploy.processes import Child, python_module
from lagr.vehicle import can_db
from lagr.vehicle.can_zenoh import ZenohBus
from lagr.wire import messages
from lagr.wire.keys import Keys
from lowlevel.commands import CommandLimits
from sim_bridge.world import load_world
from tests.helpers.driver import Commander, OdomRecorder, TruthRecorder
from tests.helpers.status import status_values
from tests.helpers.stopping import interruptible, stopped
from tests.helpers.worlds import world_yaml

KEYS = Keys()
LOG_WORLD = world_yaml("log_ahead", ["{kind: log, from: [3.0, -2.0], to: [3.0, 2.0], radius: 0.2}"])
EMPTY_WORLD = world_yaml("empty", [], half_size=60.0)


class Robot:
    """Simulator + low-level host (+ the test's commander) in lock-step."""

    def __init__(self, router: str, world: str, schedule, duration: float, pose_known: bool = True) -> None:
        w = load_world(world)
        self.children = []
        self.children.append(Child(python_module(
            "sim_bridge", "--connect", router, "--world", world, "--no-cameras", "--lockstep", "--expect", "lowlevel",
            "--expect", "test/commander", "--duration", str(duration)), name="sim"))
        ll_args = ["--datum", f"{w.gps_origin[0]},{w.gps_origin[1]}"]
        if pose_known:
            ll_args += ["--initial-pose", f"{w.start[0]},{w.start[1]},{w.start[2]}"]
        self.lowlevel = Child(python_module("lowlevel", "--connect", router, "--clock", "sim", "--lockstep",
                                            *ll_args), name="lowlevel")
        self.children.append(self.lowlevel)
        for child in self.children:
            child.wait_for_line("started", 30)
        self.commander = Commander(router, schedule)

    def close(self) -> None:
        self.commander.close()
        for child in self.children:
            child.stop()


@pytest.fixture
def world_file(tmp_path):
    def make(text: str) -> str:
        path = tmp_path / "world.yaml"
        path.write_text(text)
        return str(path)
    return make


class DriveFrames:
    def __init__(self, router: str) -> None:
        self.bus = ZenohBus("vehicle", connect=router)
        self.frames: list[tuple[float, float, float, int]] = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.stop.is_set():
            frame = self.bus.recv(0.1)
            if frame is not None and frame.arbitration_id == can_db.frame_id("DRIVE_CMD"):
                _, s = can_db.decode(frame)
                self.frames.append((frame.timestamp, s["LeftSpeed"], s["RightSpeed"], int(s["Enable"])))

    def close(self) -> None:
        self.stop.set()
        self.thread.join(2)
        self.bus.shutdown()


@pytest.mark.scenario
def test_commands_move_the_vehicle_and_a_dead_source_stops_it(router, client, world_file, inbox):
    session = client()
    truth = TruthRecorder(session)
    statuses = session.declare_subscriber(KEYS.status("lowlevel"), lambda s: inbox.add(status_values(s)))
    drive = DriveFrames(router)
    robot = Robot(router, world_file(EMPTY_WORLD), lambda t: (0.6, 0.0) if t < 3.0 else None, duration=4.5)
    try:
        truth.wait_until(4.4, timeout=90)
    finally:
        robot.close()
        drive.close()
        truth.close()
        statuses.undeclare()
    cruise = [(round(t, 3), round(left, 3)) for t, left, _, _ in drive.frames if 0 <= t <= 3.2]
    last_status = inbox.items[-1] if inbox.items else {}
    assert truth.at(2.5).v == pytest.approx(0.6, abs=0.05), (
        f"drive frames {cruise}; low-level status {last_status}")
    last_command = max(t for t in np.arange(0, 3.0, 0.1) if t < 3.0)  # commander runs at 10 Hz
    zero = [t for t, left, right, _ in drive.frames if t > last_command and left == 0 and right == 0]
    assert zero, "the low-level host must send a zero command"
    # the watchdog + one 20 ms drive cycle + the one 10 ms tick a command takes to arrive
    bound = CommandLimits().watchdog_s + 0.02 + 0.01 + 1e-3
    assert zero[0] - last_command <= bound, f"zero after {zero[0] - last_command:.3f} s (allowed {bound:.3f} s)"
    assert abs(truth.at(4.2).v) < 0.05


@pytest.mark.scenario
def test_bumper_reflex_and_bumper_hazard(router, client, world_file, inbox):
    session = client()
    truth = TruthRecorder(session)
    sub = session.declare_subscriber(KEYS.hazard(), lambda s: inbox.add(messages.decode_sample(
        s.payload.to_bytes(), str(s.encoding), "lagr_msgs/msg/Hazard")))
    drive = DriveFrames(router)
    robot = Robot(router, world_file(LOG_WORLD), lambda t: (0.5, 0.0) if t < 9.0 else (-0.3, 0.0), duration=11)
    try:
        truth.wait_until(10.9, timeout=120)
    finally:
        robot.close()
        drive.close()
        truth.close()
        sub.undeclare()
    bumped = [m for m in truth.states if m.bumper]
    assert bumped, "the robot reached the log"
    t_bump = messages.seconds(bumped[0].header.stamp)
    during = [m for m in truth.states if t_bump + 0.1 < messages.seconds(m.header.stamp) < 9.0]
    assert max(m.v for m in during) < 0.05, "no forward motion while the planner insists"
    assert max(m.x for m in truth.states) < 3.0 - 0.2 - 0.15 + 0.03
    forward_after = [f for f in drive.frames if t_bump + 0.05 < f[0] < 9.0 and (f[1] > 0 or f[2] > 0)]
    assert not forward_after, "no DRIVE_CMD drives a wheel forward while bumped"
    assert truth.at(10.8).x < truth.at(8.9).x - 0.2, "backing away is allowed"
    hits = [h for h in inbox.items if h.kind == 0]
    assert hits, "a bumper hazard is published"
    assert math.hypot(hits[0].position.x - 2.8, hits[0].position.y) < 0.3, "at the contact point"


@pytest.mark.scenario
def test_wheel_slip_in_mud_is_a_hazard_in_the_mud(router, client, inbox):
    session = client()
    sub = session.declare_subscriber(KEYS.hazard(), lambda s: inbox.add(messages.decode_sample(
        s.payload.to_bytes(), str(s.encoding), "lagr_msgs/msg/Hazard")))
    truth = TruthRecorder(session)
    robot = Robot(router, "mud_field", lambda t: (1.0, 0.0), duration=16)
    try:
        truth.wait_until(15.9, timeout=150)
    finally:
        robot.close()
        truth.close()
        sub.undeclare()
    slips = [h for h in inbox.items if h.kind == 2]
    assert slips, "slip in the mud is reported"
    assert all(6.0 < h.position.x < 11.0 and abs(h.position.y) < 3.0 for h in slips), \
        [(h.position.x, h.position.y) for h in slips]
    assert not [h for h in inbox.items if h.kind == 2 and h.position.x < 6.0], "no slip on grass"


def _figure_eight(t: float):
    if t < 5:
        return 0.8, 0.0
    phase = (t - 5) % 40
    return 0.9, 0.35 if phase < 20 else -0.35


@pytest.mark.scenario
def test_pose_tracks_truth_over_two_minutes(router, client, world_file):
    session = client()
    truth = TruthRecorder(session)
    odom = OdomRecorder(session)
    robot = Robot(router, world_file(EMPTY_WORLD), _figure_eight, duration=121)
    try:
        truth.wait_until(120.5, timeout=400)
    finally:
        robot.close()
        truth.close()
        odom.close()
    errors, heading = [], []
    times = np.array([messages.seconds(m.header.stamp) for m in truth.states])
    for o in odom.items[::10]:
        t = messages.seconds(o.header.stamp)
        i = int(np.argmin(np.abs(times - t)))
        if abs(times[i] - t) > 0.011 or t < 1.0:
            continue
        m = truth.states[i]
        errors.append(math.hypot(o.pose.pose.position.x - m.x, o.pose.pose.position.y - m.y))
        yaw = 2 * math.atan2(o.pose.pose.orientation.z, o.pose.pose.orientation.w)
        heading.append(math.degrees(math.remainder(yaw - m.yaw, 2 * math.pi)))
    assert len(errors) > 400
    rms = math.sqrt(np.mean(np.square(errors)))
    rms_heading = math.sqrt(np.mean(np.square(heading)))
    print(f"pose RMS {rms:.3f} m, heading RMS {rms_heading:.2f} deg over {len(errors)} samples")
    assert rms <= 0.3
    assert rms_heading <= 3.0


@pytest.mark.scenario
def test_a_recorded_can_trace_replays_into_the_host(router, client, tmp_path, host_process, inbox):
    trace = tmp_path / "drive.blf"
    logger = Child([*interruptible("can.logger"), "-i", "zenoh", "-c", "vehicle", "--bus-kwargs", f"connect={router}",
                    "-f", str(trace)], name="can.logger")
    logger.wait_for_line("Connected to ZenohBus", 30)
    sim = Child(python_module("sim_bridge", "--connect", router, "--no-cameras", "--duration", "3", "--rtf", "3"),
                name="sim")
    assert sim.proc.wait(timeout=60) == 0
    logger.proc.send_signal(2)
    stopped(logger)
    assert trace.stat().st_size > 1000
    # a fresh low-level host on the same bus, fed only by the replayed trace
    session = client()
    sub = session.declare_subscriber(KEYS.status("lowlevel"), lambda s: inbox.add(status_values(s)))
    host_process("lowlevel")
    player = Child([sys.executable, "-m", "can.player", "-i", "zenoh", "-c", "vehicle", str(trace)],
                   env={"LAGR_ZENOH_CONNECT": router}, name="can.player")
    try:
        assert player.proc.wait(timeout=60) == 0, player.text()
        status = inbox.wait_for(lambda items: next((s for s in items if s.get("frames_ENCODERS", 0) > 50
                                                    and s.get("frames_GPS_POSITION", 0) > 3), None), 15)
    finally:
        player.stop()
        sub.undeclare()
    assert status["pose_initialised"] is True
    assert status.get("can_error_unknown_id", 0) == 0




@pytest.mark.scenario
def test_garbage_on_the_bus_and_on_the_command_key_is_counted(router, client, host_process, inbox):
    session = client()
    sub = session.declare_subscriber(KEYS.status("lowlevel"), lambda s: inbox.add(status_values(s)))
    child = host_process("lowlevel")
    bus = ZenohBus("vehicle", connect=router)
    cmd = session.declare_publisher(KEYS.cmd(), encoding=messages.encoding_for("geometry_msgs/msg/TwistStamped"))
    try:
        for _ in range(5):
            bus.send(python_can.Message(arbitration_id=0x6AB, data=bytes(8), is_extended_id=False))
            bus.send(python_can.Message(arbitration_id=0x201, data=bytes(2), is_extended_id=False))
            cmd.put(b"\x00\x01\x00\x00garbage")
        bus._put(b"\x00\x01\x00\x00\xff\xff\xff\x7f", bus._batch_encoding)  # a batch that is not one
        nan = messages.default("geometry_msgs/msg/TwistStamped", header=messages.header(0.0))
        nan.twist.linear.x = float("nan")
        cmd.put(messages.encode(nan))
        status = inbox.wait_for(lambda items: next((s for s in items if s.get("can_error_unknown_id") == 5
                                                    and s.get("can_error_wrong_dlc") == 5
                                                    and s.get("malformed") == 5
                                                    and s.get("can_samples_malformed") == 1
                                                    and s.get("rejected") == 1), None), 15)
        assert child.proc.poll() is None, "the host keeps running"
        assert status["bus"] == "zenoh:vehicle"
    finally:
        bus.shutdown()
        cmd.undeclare()
        sub.undeclare()


@pytest.mark.scenario
def test_bad_lowlevel_arguments_are_clear(router):
    import subprocess

    result = subprocess.run(python_module("lowlevel", "--datum", "north"), capture_output=True, text=True, timeout=30)
    assert result.returncode == 2 and "--datum must be 2 comma-separated numbers" in result.stderr
    result = subprocess.run(python_module("lowlevel", "--connect", router, "--can-interface", "nonexistent_iface"),
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    assert "cannot open CAN bus nonexistent_iface:vehicle" in result.stderr and "Traceback" not in result.stderr


@pytest.mark.scenario
def test_a_restarted_host_starts_from_the_pose_it_saved(router, client, tmp_path, host_process):
    """--state-file: the pose is saved ten times a second and a new host starts from it."""
    from lowlevel.state import load_state

    state = tmp_path / "lowlevel.json"
    first = host_process("lowlevel", "--state-file", str(state), "--initial-pose", "3.0,4.0,0.5")
    pause = threading.Event()
    for _ in range(50):  # the first save comes within about a second of the pose being known (no event)
        if load_state(state) is not None:
            break
        pause.wait(0.1)
    saved = load_state(state)
    assert saved is not None and saved.pose == pytest.approx((3.0, 4.0, 0.5), abs=1e-6)
    first.stop()
    odom = OdomRecorder(client())
    second = host_process("lowlevel", "--state-file", str(state), "--initial-pose", "0,0,0")
    assert "restored the pose (3.00, 4.00, 0.50)" in second.text()
    assert saved.filter is not None and second.wait_for_line("restored the pose filter", 10)
    first_odom = odom.first()
    assert (first_odom.pose.pose.position.x, first_odom.pose.pose.position.y) == pytest.approx((3.0, 4.0))
    odom.close()
    # --fresh-state (a new mission in the same directory): the saved pose is not used
    second.stop()
    odom = OdomRecorder(client())
    third = host_process("lowlevel", "--state-file", str(state), "--initial-pose", "1.0,2.0,0", "--fresh-state")
    fresh = odom.first()
    assert (fresh.pose.pose.position.x, fresh.pose.pose.position.y) == pytest.approx((1.0, 2.0))
    assert "restored" not in third.text()
    odom.close()
