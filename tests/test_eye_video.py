"""Real cameras: the eye reads a stereo pair through OpenCV VideoCapture (here
an image sequence the test renders), rectifies it with a calibration file,
and projects what it sees into map; bad calibration files are clear errors."""

from __future__ import annotations

import math
import threading
import time
from importlib import resources

import cv2
import numpy as np
import pytest
import zenoh

from deploy.processes import python_module
from eye.video_source import CalibrationError, load_calibration
from lagr.wire import messages
from lagr.wire.keys import Keys
from sim_bridge.cameras import CameraRig
from sim_bridge.render import Scene
from sim_bridge.world import obstacle_distance, parse_world
from tests.helpers.worlds import world_yaml

KEYS = Keys()
WORLD = world_yaml("tree", ["{kind: tree, x: 3.0, y: 1.2, radius: 0.25, height: 4.0}"])  # within precise stereo range
EXAMPLE = str(resources.files("eye") / "calibration_example.yaml")


def test_example_calibration_matches_the_simulated_rig():
    calibration = load_calibration(EXAMPLE)
    rig = CameraRig()
    assert calibration.rectified.fx == pytest.approx(rig.intrinsics.fx, rel=1e-5)
    assert calibration.rectified.baseline == pytest.approx(0.12, rel=1e-5)
    assert np.allclose(calibration.rectified.left_in_base[:3, :3], rig.mount_rotation("left"), atol=1e-5)


@pytest.mark.parametrize("change, message", [
    (lambda t: t.replace("image_size: [320, 240]", "image_size: [320]"), "must be .width, height. in pixels"),
    (lambda t: t.replace("  K: [246.3784, 0, 159.5, 0, 246.3784, 119.5, 0, 0, 1]\n", "", 1), "left.K: missing"),
    (lambda t: t.replace("-29.5654", "29.5654"), "positive baseline"),
    (lambda t: t + "\n: : :\n", "YAML syntax error"),
])
def test_bad_calibration_files_name_the_field(tmp_path, change, message):
    path = tmp_path / "cal.yaml"
    path.write_text(change(open(EXAMPLE).read()))
    with pytest.raises(CalibrationError, match=message):
        load_calibration(path)


@pytest.mark.scenario
def test_eye_on_videocapture_sees_the_tree(router, client, host_process, tmp_path, inbox):
    world = parse_world(WORLD)
    rig, scene = CameraRig(), Scene(world, seed=0)
    for i in range(12):
        left, right = rig.render_pair(scene, world.start, "left", np.random.default_rng(i))
        cv2.imwrite(str(tmp_path / f"left_{i:03d}.png"), cv2.cvtColor(left.rgb, cv2.COLOR_RGB2BGR))
        cv2.imwrite(str(tmp_path / f"right_{i:03d}.png"), cv2.cvtColor(right.rgb, cv2.COLOR_RGB2BGR))
    session = client()
    sub = session.declare_subscriber(KEYS.terrain("left"), lambda s: inbox.add(messages.decode_sample(
        s.payload.to_bytes(), str(s.encoding), "lagr_msgs/msg/TerrainPatch")))
    odom = session.declare_publisher(KEYS.odom(), encoding=zenoh.Encoding(messages.encoding_for(
        "nav_msgs/msg/Odometry")))
    stop = threading.Event()

    def publish_pose():  # the low-level host's part: the robot stands at the start
        while not stop.is_set():
            msg = messages.default("nav_msgs/msg/Odometry", header=messages.header(time.time(), "map"))
            msg.pose.pose.orientation.w = 1.0
            odom.put(messages.encode(msg))
            stop.wait(0.02)

    thread = threading.Thread(target=publish_pose, daemon=True)
    thread.start()
    try:
        time.sleep(0.3)
        child = host_process("eye", "--pair", "left", "--source", "video", "--video-left",
                             str(tmp_path / "left_%03d.png"), "--video-right", str(tmp_path / "right_%03d.png"),
                             "--calibration", EXAMPLE, "--video-fps", "4")
        inbox.wait_for(lambda items: len(items) >= 3, timeout=30)
    finally:
        stop.set()
        thread.join(2)
        sub.undeclare()
        odom.undeclare()
    tree = world.obstacles[0]
    cells = [(x, y) for m in inbox.items for x, y, k in zip(m.x, m.y, m.kind, strict=True) if k == 1]
    near = [abs(obstacle_distance(tree, x, y)) for x, y in cells if math.hypot(x - tree.x, y - tree.y) < 1.0]
    assert len(near) > 10 and np.median(near) <= 0.2
    assert "cameras" in child.text()


@pytest.mark.scenario
def test_video_source_needs_its_options(router):
    import subprocess

    result = subprocess.run(python_module("eye", "--pair", "left", "--source", "video", "--connect", router),
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "--source video needs --video-left" in result.stderr and "Traceback" not in result.stderr


@pytest.mark.scenario
@pytest.mark.parametrize("fault", ["frame size", "mount under the ground"])
def test_a_calibration_that_does_not_fit_the_cameras_is_refused_at_start_in_one_line(router, tmp_path, fault):
    import subprocess

    import yaml

    calibration = yaml.safe_load(open(EXAMPLE).read())
    width, height = calibration["image_size"]
    size = (width // 2, height // 2) if fault == "frame size" else (width, height)
    if fault == "mount under the ground":
        calibration["left_in_base"]["xyz"][2] = -0.3
    path = tmp_path / "cal.yaml"
    path.write_text(yaml.safe_dump(calibration))
    for side in ("left", "right"):
        cv2.imwrite(str(tmp_path / f"{side}_000.png"), np.zeros((size[1], size[0], 3), np.uint8))
    result = subprocess.run(python_module("eye", "--pair", "left", "--source", "video", "--connect", router,
                                          "--video-left", str(tmp_path / "left_%03d.png"),
                                          "--video-right", str(tmp_path / "right_%03d.png"),
                                          "--calibration", str(path)), capture_output=True, text=True, timeout=60)
    said = [line for line in result.stderr.splitlines() if line.startswith("eye")]
    assert result.returncode == 2 and len(said) == 1, result.stderr
    assert ("the image size is not the camera's" if fault == "frame size" else "at or under it") in said[0]
