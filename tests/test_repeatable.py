"""Lock-step makes a run repeatable: the same mission twice is the same run to
the last bit.

Both runs, at the same time on the same cores, are the whole robot (``lagr up``,
every host its own process, cameras and stereo on), recorded to MCAP and read back with the ``mcap`` reader: the
vehicle's true track, the pose, every command and every vote must be equal
stamp by stamp. Only wall-time figures (the measured real-time factor, the
1 Hz status, the map the planner publishes every few wall seconds) may differ.
"""

from __future__ import annotations

import json
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from mcap.reader import make_reader

from lagr.wire import messages

SIM_SECONDS = 25
# what the robot does, each by the fields that must repeat
COMPARED = {
    "/lagr/sim/truth/state": lambda m: (m.x, m.y, m.yaw, m.v, m.omega, m.collisions),
    "/lagr/lowlevel/odom": lambda m: (m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.orientation.z),
    "/lagr/planner/cmd": lambda m: (m.twist.linear.x, m.twist.angular.z),
    "/lagr/planner/votes": lambda m: (m.chosen, m.plan_vetoed, m.total.tobytes()),
}


def run(out: Path) -> tuple[int, str]:
    out.mkdir()
    result = subprocess.run(
        ["lagr", "up", "--world", "cul_de_sac", "--mode", "feedback", "--seed", "0",
         "--timeout", str(SIM_SECONDS), "--router", "auto", "--quiet", "--out", str(out / "run"),
         "--record", str(out / "run.mcap"), "--record-exclude", "lagr/sim/camera/**",
         "--record-exclude", "lagr/sim/truth/*/depth", "--record-exclude", "lagr/sim/truth/*/label"],
        capture_output=True, text=True, timeout=400)
    return result.returncode, result.stdout[-3000:] + result.stderr[-3000:]


def track(path: Path) -> dict[str, dict[float, tuple]]:
    out: dict[str, dict[float, tuple]] = {topic: {} for topic in COMPARED}
    with path.open("rb") as f:
        for schema, channel, msg in make_reader(f).iter_messages(topics=list(COMPARED)):
            decoded = messages.decode(msg.data, schema.name)
            out[channel.topic][round(messages.seconds(decoded.header.stamp), 3)] = COMPARED[channel.topic](decoded)
    return out


@pytest.mark.scenario
@pytest.mark.timeout(480)
def test_the_same_mission_twice_in_lockstep_is_the_same_run(tmp_path):
    dirs = [tmp_path / "a", tmp_path / "b"]
    # Both at once, so each runs on a loaded machine: a sample Zenoh dropped under load would part the
    # runs (docs/decisions.md#lossless-lock-step).
    with ThreadPoolExecutor(2) as pool:
        results = list(pool.map(run, dirs))
    for code, text in results:
        assert code == 12, f"expected the {SIM_SECONDS} s timeout (exit 12), got {code}:\n{text}"
    for d in dirs:  # lock-step loses nothing: every host heard every tick of the clock
        counters = json.loads((d / "run" / "summary.json").read_text())["host_counters"]
        assert set(counters) >= {"sim", "lowlevel", "eye/left", "eye/right", "planner"}, counters
        assert all(c.get("clock_ticks_missed") == 0 for h, c in counters.items() if h != "router"), counters
    a, b = (track(d / "run.mcap") for d in dirs)
    for topic in COMPARED:
        assert len(a[topic]) >= SIM_SECONDS, f"{topic}: only {len(a[topic])} samples recorded"
        # the last moments may be cut at different points as the runs end
        stamps = sorted(t for t in set(a[topic]) & set(b[topic]) if t <= SIM_SECONDS - 0.5)
        differ = [t for t in stamps if a[topic][t] != b[topic][t]]
        assert not differ, (f"{topic} differs first at {differ[0]} s ({len(differ)} of {len(stamps)} stamps): "
                            f"{a[topic][differ[0]]} vs {b[topic][differ[0]]}")
        assert len(stamps) >= 0.9 * len(a[topic]), f"{topic}: the runs share too few stamps"
