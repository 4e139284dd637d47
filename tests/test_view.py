"""``lagr view`` forwards live traffic to a Foxglove WebSocket client, and the
shipped layout names only topics the robot (or the viewer) publishes.

The client speaks the Foxglove WebSocket protocol
with the ``websockets`` package, as the Foxglove app would (subprotocol
``foxglove.sdk.v1``, which the SDK server requires).
"""

from __future__ import annotations

import json
import re
import struct
import subprocess
import time
from pathlib import Path

import pytest
from websockets.sync.client import connect

from bag.view_topics import ViewDeriver
from deploy.processes import Child, python_module
from lagr.wire import messages
from lagr.wire.keys import Keys

ROOT = Path(__file__).resolve().parents[1]
KEYS = Keys()
LAYOUT = ROOT / "deploy" / "foxglove" / "lagr.json"


@pytest.mark.scenario
@pytest.mark.timeout(120)
def test_live_traffic_reaches_a_foxglove_client_with_schemas_and_derived_cameras(router):
    viewer = Child(python_module("bag.view", "--connect", router, "--port", "0", "--clock", "sim"), name="viewer")
    sim = None
    try:
        line = viewer.wait_for_line("Foxglove WebSocket server on", 30)
        url = re.search(r"ws://\S+", line).group(0)
        sim = Child(python_module("sim_bridge", "--connect", router, "--world", "open_field",
                                  "--camera-size", "64x48"), name="sim")
        sim.wait_for_line("started", 30)
        wanted = {"/" + KEYS.clock(), "/" + KEYS.view("camera/left/left"), "/" + KEYS.stereo("right")}
        channels: dict[str, dict] = {}
        with connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=10) as ws:
            deadline = time.monotonic() + 30
            while not wanted <= set(channels) and time.monotonic() < deadline:
                frame = ws.recv(timeout=10)
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg.get("op") == "advertise":
                        channels.update({c["topic"]: c for c in msg["channels"]})
            assert wanted <= set(channels), f"advertised: {sorted(channels)}"
            camera = channels["/" + KEYS.view("camera/left/left")]
            assert camera["schemaName"] == "sensor_msgs/msg/Image" and camera["encoding"] == "cdr"
            assert "MSG: std_msgs/Header" in camera["schema"]
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": camera["id"]}]}))
            while True:
                frame = ws.recv(timeout=20)
                if isinstance(frame, bytes) and frame[0] == 0x01:  # message data
                    sub_id, _stamp = struct.unpack_from("<IQ", frame, 1)
                    image = messages.decode(frame[13:], "sensor_msgs/msg/Image")
                    break
        assert sub_id == 7
        assert (image.width, image.height, image.encoding) == (64, 48, "rgb8")
    finally:
        if sim is not None:
            sim.stop()
        viewer.stop()


def layout_topics(node) -> set[str]:
    found: set[str] = set()
    if isinstance(node, dict):
        for key, value in node.items():
            if isinstance(key, str) and key.startswith("/"):
                found.add(key)
            found |= layout_topics(value)
    elif isinstance(node, list):
        for value in node:
            found |= layout_topics(value)
    elif isinstance(node, str) and node.startswith("/"):
        found.add(node.split(".", 1)[0])
    return found


def panel_ids(tree) -> set[str]:
    if isinstance(tree, str):
        return {tree}
    return panel_ids(tree["first"]) | panel_ids(tree["second"])


def test_the_layout_shows_map_path_trajectory_four_cameras_and_votes_from_topics_that_exist():
    layout = json.loads(LAYOUT.read_text())
    assert panel_ids(layout["layout"]) == set(layout["configById"])
    produced = {"/" + k for k in (KEYS.map(), KEYS.path(), KEYS.votes(), KEYS.status("planner"),
                                  KEYS.truth("markers"), *ViewDeriver(KEYS).derived_keys())}
    topics = layout_topics(layout["configById"])
    assert topics <= produced, f"the layout names topics nobody publishes: {topics - produced}"
    images = [c["imageMode"]["imageTopic"] for c in layout["configById"].values() if "imageMode" in c]
    assert len(images) == 4
    assert {"/" + KEYS.map(), "/" + KEYS.path(), "/" + KEYS.view("trajectory"), "/" + KEYS.votes()} <= topics


@pytest.mark.scenario
def test_add_view_gives_a_recording_the_layouts_topics(tmp_path):
    from bag.mcap_io import McapSink, read_messages

    source = tmp_path / "in.mcap"
    sink = McapSink(source)
    pair = messages.default("lagr_msgs/msg/StereoPair")
    pair.left.width, pair.left.encoding = 2, "rgb8"
    odom = messages.default("nav_msgs/msg/Odometry", header=messages.header(1.0, "map"))
    sink.write(KEYS.stereo("left"), "lagr_msgs/msg/StereoPair", messages.encode(pair), 1_000_000_000)
    sink.write(KEYS.odom(), "nav_msgs/msg/Odometry", messages.encode(odom), 1_000_000_000)
    sink.close()
    result = subprocess.run(["lagr", "bag", "add-view", str(source), str(tmp_path / "out.mcap")],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    keys = {m.key: m for m in read_messages(tmp_path / "out.mcap")}
    assert {KEYS.view("camera/left/left"), KEYS.view("camera/left/right"), KEYS.view("trajectory"),
            KEYS.stereo("left"), KEYS.odom()} <= set(keys)
    assert messages.decode(keys[KEYS.view("camera/left/left")].data, "sensor_msgs/msg/Image").width == 2
