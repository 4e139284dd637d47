"""``lagr ros2`` seen by a ROS 2 client that no one here wrote: hiroz, a native implementation of rmw_zenoh's
wire protocol (``tests/ros2_client``). It lists the bridge's topics with their ROS 2 types, receives and
decodes them, sends goals and teleop velocities; a mission run with ``lagr up --ros2`` drives to the goal it
sends."""

from __future__ import annotations

import json
import re
import threading
import time

import numpy as np
import pytest

from deploy.processes import Child
from lagr.vehicle.vehicle_profile import load_vehicle
from lagr.wire import images, messages
from lagr.wire.keys import Keys
from tests.helpers.ros2_probe import probe, probe_binary, start_probe
from tests.helpers.status import running_with_status

pytestmark = pytest.mark.scenario
KEYS = Keys()


@pytest.fixture(scope="module", autouse=True)
def hiroz_client():
    if probe_binary() is None:
        pytest.skip("cargo is not installed: the hiroz client cannot be built (https://rustup.rs)")


def _wait_until(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f"timed out after {timeout} s waiting for {what}"
        time.sleep(0.05)  # polling a status dict that a 1 Hz sample updates


class RobotStandIn:
    """What the hosts would publish, from a real Zenoh session: odometry at 20 Hz, a map, a plan and the left
    stereo pair at 2 Hz."""

    LEFT_IMAGE = (np.arange(24 * 32 * 3) % 251).astype(np.uint8).reshape(24, 32, 3)

    def __init__(self, session) -> None:
        self.session, self.stop = session, threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _put(self, key: str, msg) -> None:
        self.session.put(key, messages.encode(msg), encoding=messages.encoding_for(msg.__msgtype__))

    def _run(self) -> None:
        odom = messages.default("nav_msgs/msg/Odometry", header=messages.header(0.0, "map"), child_frame_id="base_link")
        odom.pose.pose.position.x, odom.pose.pose.position.y, odom.pose.pose.orientation.w = 1.5, -2.0, 1.0
        grid = messages.default("nav_msgs/msg/OccupancyGrid", header=messages.header(0.0, "map"),
                                data=np.array([0] * 12 + [100] * 8, dtype=np.int8))
        grid.info.width, grid.info.height, grid.info.resolution = 5, 4, 0.1
        poses = [messages.default("geometry_msgs/msg/PoseStamped", header=messages.header(0.0, "map"))
                 for _ in range(3)]
        for i, pose in enumerate(poses):
            pose.pose.position.x = float(i)
        path = messages.default("nav_msgs/msg/Path", header=messages.header(0.0, "map"), poses=poses)
        tick = 0
        while not self.stop.wait(0.05):
            now = time.time()
            odom.header = messages.header(now, "map")
            self._put(KEYS.odom(), odom)
            if tick % 10 == 0:
                grid.header, path.header = messages.header(now, "map"), messages.header(now, "map")
                self._put(KEYS.map(), grid)
                self._put(KEYS.path(), path)
                self._put(KEYS.stereo("left"), images.stereo_pair_msg(now, "left", self.LEFT_IMAGE,
                                                                     self.LEFT_IMAGE[::-1].copy(), 30.0, 0.3))
            tick += 1

    def __enter__(self) -> RobotStandIn:
        self.thread.start()
        return self

    def __exit__(self, *_) -> None:
        self.stop.set()
        self.thread.join(timeout=2)


def _topics(listing: str) -> dict[str, str]:
    return dict(line.split("\t", 1) for line in listing.splitlines() if "\t" in line)


@pytest.mark.timeout(180)
def test_hiroz_sees_the_robot_as_a_ros2_node_receives_its_data_and_its_goals_are_checked(router, client, inbox):
    session = client()
    goals = session.declare_subscriber(KEYS.goal(), lambda s: inbox.add(messages.decode(
        s.payload.to_bytes(), "geometry_msgs/msg/PoseStamped")))
    with running_with_status(session, router, "ros2_bridge", "ros2") as (_, status), RobotStandIn(session):
        # as hiroz's graph names them: the DDS form of each ROS 2 type (nav_msgs/msg/Odometry ...)
        expected = {"/lagr/odom": "nav_msgs::msg::dds_::Odometry_",
                    "/lagr/imu": "sensor_msgs::msg::dds_::Imu_",
                    "/lagr/gps/fix": "sensor_msgs::msg::dds_::NavSatFix_",
                    "/lagr/map": "nav_msgs::msg::dds_::OccupancyGrid_",
                    "/lagr/plan": "nav_msgs::msg::dds_::Path_",
                    "/lagr/cmd": "geometry_msgs::msg::dds_::TwistStamped_",
                    "/tf": "tf2_msgs::msg::dds_::TFMessage_",
                    "/lagr/markers": "visualization_msgs::msg::dds_::MarkerArray_",
                    "/lagr/eye/left/image_raw": "sensor_msgs::msg::dds_::Image_",
                    "/lagr/eye/right/camera_info": "sensor_msgs::msg::dds_::CameraInfo_",
                    "/lagr/goal_pose": "geometry_msgs::msg::dds_::PoseStamped_"}
        listed = probe(router, "topics", "30", *expected)
        assert listed.returncode == 0, listed.stdout + listed.stderr
        topics = _topics(listed.stdout)
        assert {name: topics.get(name) for name in expected} == expected, listed.stdout
        assert "/lagr/cmd_vel" not in topics, "teleop is off unless asked for"

        odom = probe(router, "echo", "/lagr/odom", "odom", "3", "30")
        assert odom.returncode == 0, odom.stdout + odom.stderr
        assert len(odom.stdout.splitlines()) == 3
        assert all("frame=map child=base_link x=1.500 y=-2.000" in line for line in odom.stdout.splitlines())
        stamps = probe(router, "attachments", "/lagr/odom", "5", "30")
        assert stamps.returncode == 0, stamps.stdout + stamps.stderr
        parsed = [re.fullmatch(r"sequence=(\d+) source_time_ns=(\d+) gid=([0-9a-f]{32})", line)
                  for line in stamps.stdout.splitlines()]
        assert all(parsed) and len(parsed) == 5, f"hiroz read every attachment: {stamps.stdout}"
        sequences = [int(m.group(1)) for m in parsed]
        assert sequences == list(range(sequences[0], sequences[0] + 5)), "one publisher's consecutive numbers"
        assert all(abs(int(m.group(2)) - time.time_ns()) < 10e9 for m in parsed), "source times in UNIX ns"
        assert len({m.group(3) for m in parsed}) == 1
        grid = probe(router, "echo", "/lagr/map", "map", "1", "30")
        assert grid.returncode == 0 and "width=5 height=4 resolution=0.100" in grid.stdout, grid.stdout + grid.stderr
        assert "cells=20 occupied=8" in grid.stdout
        plan = probe(router, "echo", "/lagr/plan", "plan", "1", "30")
        assert plan.returncode == 0 and "poses=3 last_x=2.000" in plan.stdout, plan.stdout + plan.stderr

        image = probe(router, "echo", "/lagr/eye/left/image_raw", "image", "1", "30")
        assert image.returncode == 0, image.stdout + image.stderr
        assert f"frame=left_left_optical width=32 height=24 encoding=rgb8 step=96 bytes={24 * 32 * 3} " \
               f"sum={int(RobotStandIn.LEFT_IMAGE.sum())}" in image.stdout, image.stdout
        info = probe(router, "echo", "/lagr/eye/left/camera_info", "camera_info", "1", "30")
        assert info.returncode == 0 and "width=32 height=24 fx=30.000 model=plumb_bob" in info.stdout, info.stdout

        sent = probe(router, "goal", "/lagr/goal_pose", "12", "-4", "map", "20")
        assert sent.returncode == 0, sent.stdout + sent.stderr
        goal = inbox.wait_for(lambda items: items[0] if items else None, timeout=10)
        assert (goal.pose.position.x, goal.pose.position.y, goal.header.frame_id) == (12.0, -4.0, "map")

        for args in (("1", "1", "base_link"), ("500", "0", "map")):  # an unknown frame; outside the map
            refused = probe(router, "goal", "/lagr/goal_pose", *args, "20")
            assert refused.returncode == 0, refused.stdout + refused.stderr
        _wait_until(lambda: status.get("goal_unknown_frame") == 1 and status.get("goal_outside_map") == 1,
                    15, "the bridge to count both refusals")
        assert len(inbox.items) == 1, "a refused goal never reaches the robot"
        assert status["goals"] == 1 and status["out"] > 0
    goals.undeclare()


@pytest.mark.timeout(180)
def test_teleop_from_hiroz_is_clamped_to_the_vehicle_and_stops_when_it_stops(router, client, inbox):
    session = client()
    commands = session.declare_subscriber(KEYS.cmd(), lambda s: inbox.add((time.monotonic(), messages.decode(
        s.payload.to_bytes(), "geometry_msgs/msg/TwistStamped"))))
    vehicle = load_vehicle("agilex_scout2")
    with running_with_status(session, router, "ros2_bridge", "ros2", "--teleop", "--vehicle", "agilex_scout2",
                             "--teleop-hold", "0.4") as (_, status):
        teleop = probe(router, "teleop", "/lagr/cmd_vel", "50", "0.1", "1.5", timeout=60)
        ended = time.monotonic()
        assert teleop.returncode == 0, teleop.stdout + teleop.stderr
        assert inbox.wait_for(lambda items: len(items) >= 10, timeout=10)
        time.sleep(1.0)  # after the hold has passed: nothing more may come
        received = list(inbox.items)
    commands.undeclare()
    speeds = {round(cmd.twist.linear.x, 6) for _, cmd in received}
    assert speeds == {round(vehicle.top_speed_mps, 6)}, "50 m/s clamped to the profile's top speed"
    assert {round(cmd.twist.angular.z, 6) for _, cmd in received} == {0.1}
    assert received[-1][0] - ended <= 0.4 + 0.3, "commands stop once cmd_vel has been quiet for the hold"
    assert status.get("teleop_clamped", 0) >= 1


@pytest.mark.timeout(400)
def test_lagr_up_ros2_on_a_router_it_joins_drives_to_the_goal_hiroz_sends(tmp_path, router):
    goal = (8.0, 5.0)  # off the straight line to the world's goal (25, 0): only the sent goal brings it here
    launcher = Child(["lagr", "up", "--world", "open_field", "--connect", router, "--ros2", "--out",
                      str(tmp_path / "run"), "--timeout", "250", "--log-level", "INFO"], name="lagr up")
    try:
        launcher.wait_for_line("all hosts up", 120)
        assert f"joined the Zenoh router at {router}" in launcher.text()
        listed = probe(router, "topics", "30", "/lagr/odom", "/lagr/map", "/lagr/plan", "/lagr/goal_pose",
                       "/diagnostics")
        assert listed.returncode == 0, listed.stdout + listed.stderr
        for topic, kind in (("/lagr/odom", "odom"), ("/lagr/map", "map"), ("/lagr/plan", "plan")):
            received = probe(router, "echo", topic, kind, "1", "60", timeout=90)
            assert received.returncode == 0 and received.stdout.startswith("frame=map"), \
                f"{topic}: {received.stdout}{received.stderr}"
        near = start_probe(router, "near", "/lagr/odom", *map(str, goal), "1.0", "200")
        sent = probe(router, "goal", "/lagr/goal_pose", *map(str, goal), "map", "20")
        assert sent.returncode == 0, sent.stdout + sent.stderr
        out, err = near.communicate(timeout=230)
        assert near.returncode == 0, f"{out}{err}\n{launcher.text()[-3000:]}"
        x, y = map(float, re.search(r"near x=(\S+) y=(\S+)", out).groups())
        assert abs(x - goal[0]) <= 1.0 and abs(y - goal[1]) <= 1.0
        assert launcher.proc.wait(timeout=60) == 0, "lagr up judged the mission against the sent goal: reached"
        text = launcher.text()
        assert "goal (8.00, 5.00) from ROS 2" in text and "[planner] goal (8.00, 5.00)" in text
        summary = json.loads((tmp_path / "run" / "summary.json").read_text())
        assert summary["outcome"] == "goal" and summary["goal"] == [8.0, 5.0], summary
    finally:
        launcher.stop(grace_s=60)  # SIGTERM: lagr up stops every host it started


@pytest.mark.timeout(120)
def test_a_publisher_written_from_rmw_zenoh_s_documented_wire_facts_alone_reaches_hiroz(router, client):
    """Nothing of ros2_bridge: a key, two tokens and an attachment as rmw_zenoh's design document describes
    them, so a mistake shared by the bridge and its tests cannot pass here."""
    import hashlib
    import struct

    store = messages.typestore()
    typename, dds, topic = "nav_msgs/msg/Odometry", "nav_msgs::msg::dds_::Odometry_", "/probe_ns/odom"
    type_hash = store.hash_rihs01(typename)
    session = client()
    zid = str(session.zid())
    node = f"@ros2_lv/0/{zid}/0/0/NN/%/%probe_ns/talker"
    publisher_token = f"@ros2_lv/0/{zid}/0/1/MP/%/%probe_ns/talker/%probe_ns%odom/{dds}/{type_hash}/1:2:1,10:,:,:,,"
    tokens = [session.liveliness().declare_token(node), session.liveliness().declare_token(publisher_token)]
    publisher = session.declare_publisher(f"0/probe_ns/odom/{dds}/{type_hash}")
    gid = hashlib.sha256(publisher_token.encode()).digest()[:16]
    stop = threading.Event()

    def talk() -> None:
        odom = messages.default(typename, header=messages.header(1.0, "map"), child_frame_id="base_link")
        odom.pose.pose.position.x, odom.pose.pose.position.y = 7.25, 0.5
        sequence = 0
        while not stop.wait(0.05):
            sequence += 1
            attachment = struct.pack("<qq", sequence, time.time_ns()) + bytes([16]) + gid
            publisher.put(bytes(store.serialize_cdr(odom, typename)), attachment=attachment)

    talker = threading.Thread(target=talk, daemon=True)
    talker.start()
    try:
        listed = probe(router, "topics", "20", topic)
        assert listed.returncode == 0 and _topics(listed.stdout).get(topic) == dds, listed.stdout + listed.stderr
        heard = probe(router, "echo", topic, "odom", "2", "20")
        assert heard.returncode == 0, heard.stdout + heard.stderr
        assert all("x=7.250 y=0.500" in line for line in heard.stdout.splitlines()) and heard.stdout
        attachments = probe(router, "attachments", topic, "1", "20")
        assert attachments.returncode == 0 and f"gid={gid.hex()}" in attachments.stdout, attachments.stdout
    finally:
        stop.set()
        talker.join(2)
        for token in tokens:
            token.undeclare()
        publisher.undeclare()
