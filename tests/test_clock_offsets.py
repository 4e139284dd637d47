"""Clocks that disagree across computers, in full free-running missions over network namespaces (each host
in a namespace of its own, on its own system clock, ``lagr up --netns --clock wall``) on a busy machine (a
process spinning on each core), with one clock made wrong on purpose (``--clock-shift``): a correct clock and
one 5 ms off are never reported, 30 ms is reported within seconds of the host's start, and a low-level clock
200 ms off makes both eyes stop mapping and the robot wait until the shift ends, then reach its goal."""

from __future__ import annotations

import json
import re
import subprocess

import pytest

from bench.machine import spinning_cores

pytestmark = pytest.mark.scenario


def _mission(tmp_path, *args: str) -> tuple[dict, str]:
    from deploy.netns import unavailable_reason

    reason = unavailable_reason()
    if reason:
        pytest.skip(reason)
    summary = tmp_path / "summary.json"
    with spinning_cores(2):
        result = subprocess.run(["lagr", "up", "--world", "open_field", "--netns", "--clock", "wall", "--out",
                                 str(tmp_path / "run"), "--summary", str(summary), *args],
                                capture_output=True, text=True, timeout=420)
    out = result.stdout + result.stderr
    assert result.returncode == 0, out[-5000:]
    return json.loads(summary.read_text()), out


@pytest.mark.timeout(450)
def test_correct_and_5_ms_clocks_are_never_reported_and_30_ms_is_within_seconds(tmp_path):
    summary, out = _mission(tmp_path, "--clock-shift", "eye/left=5", "--clock-shift", "eye/right=30",
                            "--timeout", "150")
    assert summary["outcome"] == "goal" and summary["collisions"] == 0
    offsets = summary["clock_offset_ms"]
    assert abs(offsets["eye/left"] - 5) < 2 and abs(offsets["eye/right"] - 30) < 3, offsets
    assert all(offsets[h] < 2 for h in ("planner", "sim", "router")) and "lowlevel" not in offsets, \
        "the correct clocks' worst settled offsets; the reference measures nothing"
    warned = [line for line in out.splitlines() if "off the low-level host's, over the" in line]
    assert warned and all(line.startswith("eye/right") for line in warned), warned
    assert "warning bound of 10 ms" in warned[0] and "hard bound" not in "".join(warned)
    assert _logged_at(out, "[eye/right] this computer's clock is") - _logged_at(out, "[eye/right] started") < 10
    assert "not mapping" not in out and "no terrain from either eye" not in out
    assert re.search(r"clock \+3\d ms \(eye/right\)", out), "the progress line shows the worst clock"


@pytest.mark.timeout(450)
def test_a_low_level_clock_200_ms_off_stops_the_mapping_and_the_robot_until_it_is_put_right(tmp_path):
    summary, out = _mission(tmp_path, "--clock-shift", "lowlevel=200:25", "--timeout", "200", "--stuck-after", "150")
    assert summary["outcome"] == "goal" and summary["collisions"] == 0, summary
    offsets = summary["clock_offset_ms"]
    assert 190 < offsets["eye/left"] < 210 and 190 < offsets["eye/right"] < 210, offsets
    for eye in ("eye/left", "eye/right"):
        stopped = [line for line in out.splitlines() if line.startswith(eye) and "not mapping:" in line]
        said = re.search(r"clock is (-\d+) ms \(±(\d+)\) off the low-level host's", stopped[0] if stopped else "")
        assert len(stopped) == 1 and said, stopped
        assert abs(int(said[1]) + 200) <= int(said[2]) + 3, "the true offset lies within the stated uncertainty"
        land = re.search(r"land (\d+\.\d\d) m off", stopped[0])
        assert land and abs(float(land[1]) - 8 * abs(int(said[1])) / 1e3) < 0.01, "the consequence at 8 m, in metres"
        assert any(line.startswith(eye) and "mapping again" in line for line in out.splitlines())
    stopped_at, driving_at = (_logged_at(out, "[planner] " + text) for text in (
        "no terrain from either eye for 1.0 s: stopping", "terrain again: driving on"))
    assert 15 < driving_at - stopped_at < 40, "the robot waited until the clocks agreed again"


def _logged_at(out: str, text: str) -> float:
    """The time of day, in seconds, a host logged ``text`` (its log line's own time)."""
    line = next(line for line in out.splitlines() if text in line)
    h, m, s = re.search(r"(\d\d):(\d\d):(\d\d,\d\d\d)", line).groups()
    return int(h) * 3600 + int(m) * 60 + float(s.replace(",", "."))
