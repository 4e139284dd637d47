"""The paper's cul-de-sac as one whole ``lagr up`` run (lock-step, seed 0), and a failed run's
figures in full; the feedback run is shared by the tests that need it (``conftest.py``)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

# What a lock-step run repeats to the last bit (the pose error is sampled on wall time, so not it).
COURSE = ("outcome", "sim_time_s", "path_length_m", "collisions", "bumper_hits", "feedback_points",
          "min_clearance_m", "goal_distance_m")


def cul_de_sac_mission(out: Path, mode: str, *extra: str) -> dict:
    result = subprocess.run(["lagr", "up", "--world", "cul_de_sac", "--mode", mode, "--router", "auto", "--quiet",
                             "--out", str(out), *extra], capture_output=True, text=True, timeout=900)
    summary = json.loads((out / "summary.json").read_text())
    assert result.returncode == {"goal": 0, "collision": 10, "stuck": 11, "timeout": 12}[summary["outcome"]]
    return summary


def brief(s: dict) -> str:
    """A failed run's figures in full (pytest cuts a dict short), for a CI log that is all there is of it."""
    keys = ("outcome", "sim_time_s", "path_length_m", "goal_distance_m", "collisions", "feedback_points",
            "min_clearance_m", "pose_error_m", "real_time_factor")
    return ", ".join(f"{k} {s.get(k)}" for k in keys)
