"""The launcher's mission monitor ends the mission at the truth sample that decides it.

Stopping the hosts after the goal takes wall time, and the simulator's truth keeps
coming meanwhile: what the summary says (time to the goal, path length, feedback points) must be
that sample's, not the moment the hosts happened to stop.
"""

from __future__ import annotations

import math
import time

import pytest

from deploy.mission import MissionMonitor, MissionRules
from lagr.wire import messages, status
from lagr.wire.keys import Keys
from sim_bridge.world import load_world

KEYS = Keys()


def _truth(t: float, x: float):
    return messages.default("lagr_msgs/msg/SimTruth", header=messages.header(t, "map"), x=x, y=0.0)


@pytest.mark.timeout(60)
def test_the_summary_is_the_moment_the_goal_was_reached_not_when_the_hosts_stopped(client):
    world = load_world("open_field")
    monitor = MissionMonitor(client(), KEYS, world, MissionRules(goal=world.goal), emit=lambda _: None)
    try:
        goal_x = world.goal[0]
        # 1 m/s along x toward the goal: within its 1 m at t = goal_x - 1, then on while the hosts stop
        for step in range(int(goal_x) + 5):
            monitor._take(monitor._on_truth, _truth(float(step), float(step)))
            if step == int(goal_x):  # the planner's feedback, heard while the hosts stop
                monitor._take(monitor._on_feedback, messages.default("lagr_msgs/msg/FeedbackPoint"))
        summary = monitor.summary(world.name, "feedback", 0, 1.0)
    finally:
        monitor.close()
    assert monitor.finished.is_set()
    assert summary["outcome"] == "goal"
    assert summary["sim_time_s"] == pytest.approx(goal_x - 1.0)
    assert summary["path_length_m"] == pytest.approx(goal_x - 1.0)
    assert summary["feedback_points"] == 0


def _status(host: str, **values):
    kv = messages.msg_class("diagnostic_msgs/msg/KeyValue")
    entry = messages.default("diagnostic_msgs/msg/DiagnosticStatus", name=host,
                             values=[kv(key=k, value=v) for k, v in status.encode_fields(host, values)])
    return messages.default(status.ARRAY, header=messages.header(0.0), status=[entry])


class _Sample:
    """What the monitor reads of a Zenoh sample."""

    def __init__(self, key: str, msg) -> None:
        self.key_expr, self.encoding = key, messages.encoding_for(msg.__msgtype__)
        self.payload = type("Payload", (), {"to_bytes": staticmethod(lambda: messages.encode(msg))})()


@pytest.mark.timeout(60)
def test_a_host_still_starting_is_not_reported_silent_one_that_stopped_is_and_the_worst_clock_shows(client,
                                                                                                     monkeypatch):
    import deploy.mission as mission

    monkeypatch.setattr(mission, "SILENT_AFTER_S", 0.05)
    said: list[str] = []
    world = load_world("open_field")
    monitor = MissionMonitor(client(), KEYS, world, MissionRules(goal=world.goal), emit=said.append)
    try:
        monitor._on_status(_Sample(KEYS.status("eye/left"), _status("eye/left", clock_offset_ms=-31.5)))
        monitor._on_status(_Sample(KEYS.status("planner"), _status("planner", clock_offset_ms=2.0)))
        time.sleep(0.1)  # longer than the (patched) silence bound: nothing else is waited for here
        silent = monitor.check_liveness()
        line = monitor.progress_line()
        summary = monitor.summary(world.name, "feedback", 0, 1.0)
    finally:
        monitor.close()
    assert sorted(silent) == ["eye/left", "planner"], "heard from, then silent"
    assert not any("lowlevel" in s or "eye/right" in s for s in said), "never heard from: still starting"
    assert line.endswith("clock -32 ms (eye/left)")
    assert summary["clock_offset_ms"] == {"eye/left": 31.5, "planner": 2.0}


def _path(points):
    poses = []
    for x, y in points:
        pose = messages.default("geometry_msgs/msg/PoseStamped", header=messages.header(0.0, "map"))
        pose.pose.position.x, pose.pose.position.y = x, y
        poses.append(pose)
    return messages.default("nav_msgs/msg/Path", header=messages.header(0.0, "map"), poses=poses)


def _truth_at(t: float, x: float, y: float):
    return messages.default("lagr_msgs/msg/SimTruth", header=messages.header(t, "map"), x=x, y=y)


@pytest.mark.timeout(60)
def test_loitering_on_the_same_route_is_stuck_but_a_detour_along_a_new_route_is_progress(client):
    world = load_world("open_field")
    rules = MissionRules(goal=(20.0, 0.0), stuck_after_s=30.0, timeout_s=500.0)
    loiter = MissionMonitor(client(), KEYS, world, rules, emit=lambda _: None)
    detour = MissionMonitor(client(), KEYS, world, rules, emit=lambda _: None)
    try:
        for step in range(0, 600):  # 0.1 s steps: back and forth between x 5 and 6, the route straight ahead
            t = step * 0.1
            x = 5.5 + 0.5 * math.sin(t)
            loiter._take(loiter._on_truth, _truth_at(t, x, 0.0))
            loiter._take(loiter._on_path, _path([(x, 0.0), (20.0, 0.0)]))
        # the other robot is told the way ahead is shut and drives a detour away from the goal: 10 m back
        # west, then north and east round; the distance to the goal grows for the first 40 s
        route = [(5.0, 0.0), (-5.0, 0.0), (-5.0, 15.0), (20.0, 15.0), (20.0, 0.0)]
        for step in range(0, 600):
            t = step * 0.1
            x = 5.0 - 0.25 * t  # 0.25 m/s west along the detour's first leg
            detour._take(detour._on_truth, _truth_at(t, x, 0.0))
            detour._take(detour._on_path, _path([(x, 0.0), *route[1:]]) if t > 1 else _path([(x, 0.0), (20.0, 0.0)]))
    finally:
        loiter.close()
        detour.close()
    assert loiter.state.outcome == "stuck" and loiter.state.sim_time_s < 40, "loitering: no progress at all"
    assert detour.state.outcome is None, "40 s of driving away from the goal along the plan is progress"


@pytest.mark.timeout(60)
def test_a_route_the_map_shortens_while_the_robot_rocks_in_place_is_not_progress(client):
    """Rocking on the spot drives a path, and cells seen free shorten the planner's route; neither is the
    robot getting anywhere, so together they are not either."""
    world = load_world("open_field")
    rules = MissionRules(goal=(20.0, 0.0), stuck_after_s=30.0, timeout_s=500.0)
    rocking = MissionMonitor(client(), KEYS, world, rules, emit=lambda _: None)
    try:
        for step in range(0, 600):
            t = step * 0.1
            x = 5.5 + 0.2 * math.sin(t)  # about 0.13 m of path a second, 0.4 m from end to end
            bend = max(0.0, 12.0 - 0.6 * (t // 5))  # the route's detour 0.6 m shorter every 5 s
            rocking._take(rocking._on_truth, _truth_at(t, x, 0.0))
            rocking._take(rocking._on_path, _path([(x, 0.0), (12.0, bend), (20.0, 0.0)]))
    finally:
        rocking.close()
    assert rocking.state.outcome == "stuck" and rocking.state.sim_time_s < 40


@pytest.mark.timeout(60)
def test_a_goal_sent_while_the_mission_runs_is_the_one_it_is_judged_against(client):
    world = load_world("open_field")
    said: list[str] = []
    monitor = MissionMonitor(client(), KEYS, world, MissionRules(goal=world.goal, stuck_after_s=12.0),
                             emit=said.append)

    def at(t: float, x: float, y: float = 0.0) -> None:
        monitor._take(monitor._on_truth, messages.default("lagr_msgs/msg/SimTruth", header=messages.header(t, "map"),
                                                          x=x, y=y))

    try:
        for step in range(4):  # towards the world's goal, then standing from 3 s on
            at(float(step), float(step))
        for step in range(4, 11):
            at(float(step), 3.0)
        # rviz2's 2D Goal Pose at 10 s, further than the old one, as the planner's status names it
        monitor._on_status(_Sample(KEYS.status("planner"), _status("planner", goal_x=31.0, goal_y=-14.0)))
        for step in range(11, 21):  # 17 s without progress towards the old goal, 10 s since the new one
            at(float(step), 3.0)
        assert not monitor.finished.is_set(), "progress towards the new goal counts from its arrival"
        at(21.0, 30.5, -13.8)
        summary = monitor.summary(world.name, "feedback", 0, 1.0)
    finally:
        monitor.close()
    assert summary["outcome"] == "goal" and summary["goal"] == [31.0, -14.0]
    assert summary["goal_distance_m"] == pytest.approx(math.hypot(0.5, 0.2), abs=1e-3)
    assert any("the goal is now (31.00, -14.00)" in line for line in said)


@pytest.mark.timeout(60)
def test_the_planner_s_goal_in_its_status_is_the_mission_s(client):
    world = load_world("open_field")
    monitor = MissionMonitor(client(), KEYS, world, MissionRules(goal=world.goal), emit=lambda _: None)
    try:
        monitor._on_status(_Sample(KEYS.status("planner"), _status("planner", goal_x=2.0, goal_y=-1.0,
                                                                   at_goal=False)))
        monitor._take(monitor._on_truth, messages.default("lagr_msgs/msg/SimTruth", header=messages.header(1.0, "map"),
                                                          x=2.1, y=-0.8))
        summary = monitor.summary(world.name, "feedback", 0, 1.0)
    finally:
        monitor.close()
    assert summary["goal"] == [2.0, -1.0] and summary["outcome"] == "goal"
