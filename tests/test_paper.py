"""The paper's central result, as full distributed runs over localhost: in
the cul-de-sac, the planner with feedback to the map reaches the goal; the
planner with reactive controllers but no feedback does not (and does not
collide); on a second, wide and high stereo rig the same; free-running on a loaded machine, the robot with
feedback still gets out."""

from __future__ import annotations

import pytest

from bench.machine import spinning_cores
from tests.helpers.cul_de_sac import brief, cul_de_sac_mission


@pytest.mark.scenario
@pytest.mark.timeout(960)
def test_cul_de_sac_with_feedback_reaches_the_goal(feedback_mission):
    s = feedback_mission
    assert s["outcome"] == "goal", brief(s)
    assert s["collisions"] == 0


@pytest.mark.scenario
@pytest.mark.timeout(960)
def test_cul_de_sac_planner_reactive_without_feedback_does_not(tmp_path):
    s = cul_de_sac_mission(tmp_path, "planner-reactive", "--timeout", "240", "--stuck-after", "60")
    assert s["outcome"] in ("stuck", "timeout"), brief(s)
    assert s["collisions"] == 0
    assert s["feedback_points"] == 0


@pytest.mark.scenario
@pytest.mark.timeout(960)
def test_an_agilex_scout2_on_its_own_protocol_leaves_the_cul_de_sac_with_feedback(tmp_path):
    """The whole mission on the AgileX protocol: the simulated base starts in standby and drives only
    on 0x111 once the low-level host has put it in CAN mode, so reaching the goal takes every step."""
    s = cul_de_sac_mission(tmp_path, "feedback", "--vehicle", "agilex_scout2")
    assert s["vehicle"] == "agilex_scout2"
    assert s["outcome"] == "goal", brief(s)
    assert s["collisions"] == 0 and s["feedback_points"] >= 1, brief(s)


@pytest.mark.scenario
@pytest.mark.timeout(960)
def test_on_a_wide_high_stereo_rig_the_robot_with_feedback_leaves_the_cul_de_sac_and_without_it_does_not(tmp_path):
    """A second rig (lagr_high_rig: 480x320, 80°, 0.30 m apart, 1.5 m up): the simulator renders it, the eyes
    derive their settings from its calibration, and the paper's claim holds on it as on the paper's rig."""
    s = cul_de_sac_mission(tmp_path / "feedback", "feedback", "--vehicle", "lagr_high_rig")
    assert s["vehicle"] == "lagr_high_rig" and s["outcome"] == "goal", brief(s)
    assert s["collisions"] == 0 and s["feedback_points"] >= 1, brief(s)
    s = cul_de_sac_mission(tmp_path / "planner-reactive", "planner-reactive", "--vehicle", "lagr_high_rig",
                           "--timeout", "240", "--stuck-after", "60")
    assert s["outcome"] in ("stuck", "timeout") and s["collisions"] == 0, brief(s)


@pytest.mark.scenario
@pytest.mark.timeout(960)
def test_free_running_on_a_loaded_machine_the_robot_still_leaves_the_cul_de_sac(tmp_path):
    """As on a robot: every host on its own clock at real time, no lock-step to wait for a slow one, and two
    processes spinning on the machine's cores beside them. The stack must still see, veto, feed back and reach
    the goal, and say how long it took to react."""
    with spinning_cores(2):
        s = cul_de_sac_mission(tmp_path, "feedback", "--rtf", "1", "--timeout", "240")
    assert s["outcome"] == "goal", brief(s)
    assert s["collisions"] == 0 and s["feedback_points"] >= 1, brief(s)
    assert s["lag_ms"]["p50"] > 0 and s["lag_ms"]["p95"] >= s["lag_ms"]["p50"], s.get("lag_ms")
