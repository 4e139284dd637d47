"""The paper's central result, as full distributed runs over localhost: in
the cul-de-sac, the planner with feedback to the map reaches the goal; the
planner with reactive controllers but no feedback does not (and does not
collide)."""

from __future__ import annotations

import json
import subprocess

import pytest


def mission(tmp_path, mode: str, *extra: str) -> dict:
    result = subprocess.run(["lagr", "up", "--world", "cul_de_sac", "--mode", mode, "--router", "auto", "--quiet",
                             "--out", str(tmp_path), *extra], capture_output=True, text=True, timeout=900)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert result.returncode == {"goal": 0, "collision": 10, "stuck": 11, "timeout": 12}[summary["outcome"]]
    return summary


def brief(s: dict) -> str:
    """A failed run's figures in full (pytest cuts a dict short), for a CI log that is all there is of it."""
    keys = ("outcome", "sim_time_s", "path_length_m", "goal_distance_m", "collisions", "feedback_points",
            "min_clearance_m", "pose_error_m", "real_time_factor")
    return ", ".join(f"{k} {s.get(k)}" for k in keys)


@pytest.mark.scenario
@pytest.mark.timeout(960)
def test_cul_de_sac_with_feedback_reaches_the_goal(tmp_path):
    s = mission(tmp_path, "feedback", "--timeout", "240")
    assert s["outcome"] == "goal", brief(s)
    assert s["collisions"] == 0


@pytest.mark.scenario
@pytest.mark.timeout(960)
def test_cul_de_sac_planner_reactive_without_feedback_does_not(tmp_path):
    s = mission(tmp_path, "planner-reactive", "--timeout", "240", "--stuck-after", "60")
    assert s["outcome"] in ("stuck", "timeout"), brief(s)
    assert s["collisions"] == 0
    assert s["feedback_points"] == 0
