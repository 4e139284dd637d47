"""Each eye as its own process against the running simulator and low-level
host over Zenoh, in lock-step: patches at 4 Hz, in the right place in map,
each pair covering its own side."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lagr.wire import messages
from lagr.wire.keys import Keys
from sim_bridge.world import obstacle_distance, parse_world
from tests.helpers.driver import Commander
from tests.helpers.hosts import lockstep_lowlevel_and_eyes, lockstep_sim
from tests.helpers.worlds import world_yaml

KEYS = Keys()
# both within the range where stereo places obstacles precisely (eye.terrain.obstacle_range, 3.8 m)
WORLD = world_yaml("two_trees", ["{kind: tree, x: 3.0, y: 1.2, radius: 0.25, height: 4.0}",
                                "{kind: tree, x: 3.2, y: -1.4, radius: 0.3, height: 4.0}"])


@pytest.fixture
def robot(router, tmp_path):
    path = tmp_path / "two_trees.yaml"
    path.write_text(WORLD)
    children = [lockstep_sim(router, str(path), ["lowlevel", "eye/left", "eye/right", "test/commander"], 6),
                *lockstep_lowlevel_and_eyes(router)]
    for child in children:
        child.wait_for_line("started", 30)
    commander = Commander(router, lambda t: (0.0, 0.0))
    yield parse_world(WORLD), children
    commander.close()
    for child in children:
        child.stop()


@pytest.mark.scenario
def test_eyes_publish_terrain_at_4hz_in_the_right_place(robot, client, inbox):
    world, children = robot
    session = client()
    subs = [session.declare_subscriber(KEYS.terrain(pair), lambda s: inbox.add(messages.decode_sample(
        s.payload.to_bytes(), str(s.encoding), "lagr_msgs/msg/TerrainPatch"))) for pair in ("left", "right")]
    trav = []
    subs.append(session.declare_subscriber(KEYS.traversability("left"), lambda s: trav.append(1)))
    try:
        inbox.wait_for(lambda items: sum(1 for m in items if messages.seconds(m.header.stamp) > 5.0) >= 2, 120)
    finally:
        for sub in subs:
            sub.undeclare()
    for pair in ("left", "right"):
        patches = [m for m in inbox.items if m.pair == pair]
        stamps = sorted(messages.seconds(m.header.stamp) for m in patches)
        gaps = np.diff(stamps)
        assert len(stamps) >= 15, f"{pair}: {len(stamps)} patches"
        assert np.median(gaps) == pytest.approx(0.25, abs=0.011), f"{pair} at {1 / np.median(gaps):.1f} Hz"
        cells = [(x, y) for m in patches for x, y, k in zip(m.x, m.y, m.kind, strict=True) if k == 1]
        tree = world.obstacles[0] if pair == "left" else world.obstacles[1]
        near = [obstacle_distance(tree, x, y) for x, y in cells if math.hypot(x - tree.x, y - tree.y) < 1.0]
        assert len(near) > 20, f"{pair} sees its tree"
        assert np.median(np.abs(near)) <= 0.2, f"{pair} tree cells {np.median(np.abs(near)):.2f} m off its surface"
        bearings = [math.atan2(y, x) for m in patches for x, y in zip(m.x, m.y, strict=True)]
        side = float(np.median(bearings))  # the pairs look 20 degrees either side of ahead
        assert side > 0.15 if pair == "left" else side < -0.15, f"{pair} pair covers its own side ({side:.2f} rad)"
    assert trav, "traversability patches are published too"
    for child in children[2:]:
        assert child.proc.poll() is None
