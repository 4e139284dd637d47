"""The planning host with the simulator, the low-level host and both eyes,
each its own process over Zenoh in lock-step: the robot drives round a tree
in its way to the goal; the map survives a restart."""

from __future__ import annotations

import math

import pytest

from deploy.processes import Child, python_module
from lagr.wire import messages
from lagr.wire.keys import Keys
from tests.helpers.driver import TruthRecorder
from tests.helpers.hosts import lockstep_lowlevel_and_eyes, lockstep_sim

KEYS = Keys()
GOAL = "9,0"
WORLD = """
name: detour
gps_origin: {lat: 33.7756, lon: -84.3963}
bounds: {xmin: -10, ymin: -10, xmax: 20, ymax: 10}
start: {x: 0.0, y: 0.0, yaw: 0.0}
goal: {x: 9.0, y: 0.0}
obstacles:
  - {kind: tree, x: 4.5, y: 0.3, radius: 0.3, height: 4.0}
  - {kind: tree, x: 7.0, y: 2.5, radius: 0.25, height: 4.0}
"""


def start_robot(router: str, world: str, map_file: str, mode: str = "feedback", duration: float = 40.0,
                fresh: bool = True) -> list[Child]:
    hosts = ["lowlevel", "eye/left", "eye/right", "planner"]
    children = [
        lockstep_sim(router, world, hosts, duration),
        *lockstep_lowlevel_and_eyes(router),
        Child(python_module("planner_host", "--connect", router, "--clock", "sim", "--lockstep", "--goal", GOAL,
                            "--control", mode, "--map-file", map_file, "--map-size", "60",
                            *(["--fresh-map"] if fresh else [])), name="planner"),
    ]
    for child in children:
        child.wait_for_line("started", 60)
    return children


@pytest.mark.scenario
def test_planning_host_drives_round_a_tree_to_the_goal(router, client, tmp_path):
    world = tmp_path / "detour.yaml"
    world.write_text(WORLD)
    truth = TruthRecorder(client())
    children = start_robot(router, str(world), str(tmp_path / "map.npz"), duration=60.0)
    try:
        truth.wait_until(59.5, timeout=400)
    finally:
        for child in children:
            child.stop()
        truth.close()
    final = truth.states[-1]
    assert max(m.collisions for m in truth.states) == 0, "no collision"
    reached = [m for m in truth.states if math.hypot(m.x - 9.0, m.y) < 1.0]
    assert reached, f"the goal was not reached; ended at ({final.x:.2f}, {final.y:.2f})"
    planner_log = children[-1].text()
    assert "goal reached" in planner_log
    assert (tmp_path / "map.npz").exists(), "the map was saved"


@pytest.mark.scenario
def test_map_restores_after_a_restart_and_is_served_on_request(router, client, tmp_path, host_process):
    from planner_host.gridmap import GridSpec
    from planner_host.mapper import Mapper

    mapper = Mapper(GridSpec.centred(60.0))
    for _ in range(2):  # two looks: a confirmed obstacle
        mapper.add_terrain([3.0, 3.1], [0.0, 0.0], [1, 1], [0.5, 0.5], [1.0, 1.0])
    path = tmp_path / "map.npz"
    mapper.save(path)
    child = host_process("planner_host", "--map-file", str(path), "--map-size", "60")
    assert "restored the map" in child.text()
    session = client()
    replies = list(session.get(KEYS.map(), timeout=10.0))
    grid = messages.decode_sample(replies[0].ok.payload.to_bytes(), str(replies[0].ok.encoding),
                                  "nav_msgs/msg/OccupancyGrid")
    assert 100 in set(int(v) for v in grid.data), "the restored obstacle is in the served map"
