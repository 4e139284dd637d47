"""The launcher's mission monitor ends the mission at the truth sample that decides it.

Stopping the hosts after the goal takes wall time, and the simulator's truth keeps
coming meanwhile: what the summary says (time to the goal, path length, feedback points) must be
that sample's, not the moment the hosts happened to stop.
"""

from __future__ import annotations

import pytest

from deploy.mission import MissionMonitor, MissionRules
from lagr import messages
from lagr.keys import Keys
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
