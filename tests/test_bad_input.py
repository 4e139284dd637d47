"""Bad world files, configs and command lines: one clear message and a
non-zero exit, never a traceback. Each case names what it feeds and a piece
of the message the user must see; docs/reliability.md lists them."""

from __future__ import annotations

import subprocess
import sys

import pytest

PY = [sys.executable, "-m"]

BAD_WORLD = ("name: w\ngps_origin: {lat: 33.7, lon: -84.3}\nbounds: {xmin: 0, ymin: 0, xmax: 10, ymax: 10}\n"
             "start: {x: 1, y: 1, yaw: 0}\n")  # no goal
BROKEN_YAML = "name: w\nobstacles: [\n"
NEGATIVE = (BAD_WORLD + "goal: {x: 5, y: 5}\nobstacles:\n  - {kind: tree, x: 3, y: 3, radius: -1, height: 2}\n")


def files(tmp_path) -> dict[str, str]:
    written = {
        "no_goal.yaml": BAD_WORLD, "broken.yaml": BROKEN_YAML, "negative.yaml": NEGATIVE,
        "bad.json5": "{ mode: 'client', connect: { endpoints: [ }", "list.json5": "[1, 2]",
        "controllers.yaml": "veto-stereo: {margin_m: banana}\n", "junk.mcap": "not mcap",
        "vehicle.yaml": "name: v\nbody: {length_m: 0.5}\n",
    }
    for name, text in written.items():
        (tmp_path / name).write_text(text)
    return {name: str(tmp_path / name) for name in written}


CASES = [
    # (id, argv with {file} placeholders, text the message must contain, needs a router)
    ("world-missing", ["lagr", "up", "--world", "{tmp}/nowhere.yaml"], "nowhere.yaml", False),
    ("world-no-goal", ["lagr", "up", "--world", "{no_goal.yaml}"], "goal", False),
    ("world-broken-yaml", ["lagr", "up", "--world", "{broken.yaml}"], "broken.yaml", False),
    ("world-negative-radius", ["lagr", "up", "--world", "{negative.yaml}"], "radius", False),
    ("sim-world", PY + ["sim_bridge", "--world", "{negative.yaml}"], "radius", True),
    ("sim-camera-size", PY + ["sim_bridge", "--camera-size", "10x10"], "outside 64x48", False),
    ("planner-map-size", PY + ["planner_host", "--map-size", "5"], "--map-size", True),
    ("planner-goal", PY + ["planner_host", "--goal", "east"], "--goal", False),
    ("planner-area", PY + ["planner_host", "--area=5,0,-5,10"], "min < max", False),
    ("planner-map-evidence", PY + ["planner_host", "--map-evidence", "lots"], "--map-evidence", False),
    ("planner-controllers", PY + ["planner_host", "--controllers", "{controllers.yaml}"], "margin_m", True),
    ("eye-pair", PY + ["eye", "--pair", "middle"], "invalid choice", False),
    ("eye-video-without-camera", PY + ["eye", "--pair", "left", "--source", "video"], "--video-left", True),
    ("lowlevel-datum", PY + ["lowlevel", "--datum", "north"], "--datum", False),
    ("zenoh-config-invalid", ["lagr", "router", "--zenoh-config", "{bad.json5}"], "not valid JSON5", False),
    ("zenoh-config-not-object", PY + ["eye", "--pair", "left", "--zenoh-config", "{list.json5}"], "object", False),
    ("zenoh-config-missing", PY + ["lowlevel", "--zenoh-config", "{tmp}/none.json5"], "cannot read", False),
    ("router-unreachable", PY + ["lowlevel", "--connect", "tcp/127.0.0.1:9", "--connect-timeout", "1"],
     "cannot reach the Zenoh router", False),
    ("record-suffix", ["lagr", "record", "-o", "{tmp}/x.txt"], ".mcap", False),
    ("replay-missing", ["lagr", "replay", "{tmp}/none.mcap"], "no such file", False),
    ("bag-junk", ["lagr", "bag", "info", "{junk.mcap}"], "not an MCAP file", False),
    ("experiment-runs", ["lagr", "experiment", "paper", "--runs", "0"], "at least 1", False),
    ("certs-ip", ["lagr", "certs", "{tmp}/pki", "--router-ip", "ten.0.0.1"], "not an IP address", False),
    ("up-rtf", ["lagr", "up", "--rtf", "0"], "positive", False),
    ("up-mode", ["lagr", "up", "--mode", "fast"], "invalid choice", False),
    ("bench-only", ["lagr", "bench", "--only", "nothing"], "nothing", False),
    ("vehicle-unknown", PY + ["lowlevel", "--vehicle", "tank"], "no vehicle named 'tank'", False),
    ("vehicle-bad-file", ["lagr", "up", "--vehicle", "{vehicle.yaml}"], "vehicle.yaml: wheels: missing", False),
    ("vehicle-bad-file-planner", PY + ["planner_host", "--vehicle", "{vehicle.yaml}"], "wheels: missing", False),
    ("lowlevel-gps-port", PY + ["lowlevel", "--gps", "/dev/ttyNONE0"], "cannot open the GPS receiver", True),
    ("calibrate-no-images", ["lagr", "calibrate", "stereo", "{tmp}/l*.png", "{tmp}/r*.png", "--board", "9x6",
                             "--square", "0.03", "--out", "{tmp}/c.yaml"], "0 left and 0 right images", False),
]


@pytest.mark.scenario
@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_gives_one_clear_message(case, tmp_path, router):
    _, argv, expected, needs_router = case
    paths = files(tmp_path)
    argv = [paths[a[1:-1]] if a[1:-1] in paths else a.replace("{tmp}", str(tmp_path)) for a in argv]
    if needs_router:
        argv += ["--connect", router]
    result = subprocess.run(argv, capture_output=True, text=True, timeout=90)
    out = result.stdout + result.stderr
    assert result.returncode != 0, out
    assert "Traceback" not in out, out
    assert expected in out, out
