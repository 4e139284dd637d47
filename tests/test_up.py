"""``lagr up``: the whole robot as separate processes for one mission.

The mission runs for real (simulator — the network's router by default, or
a router of its own —, low-level host, both eyes, planning host, each its own
process over localhost Zenoh); the tests read
the summary JSON and the launcher's output, and check with the kernel that
no process is left behind.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time

import pytest

from bench.system import cpu_per_sim_second
from deploy.processes import Child
from deploy.supervisor import HostSpec, Supervisor

SUMMARY_FIELDS = {"world", "mode", "seed", "outcome", "sim_time_s", "wall_time_s", "path_length_m", "collisions",
                  "bumper_hits", "feedback_points", "min_clearance_m", "goal_distance_m"}


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ")[1][0] != "Z"
    except (FileNotFoundError, IndexError):
        return False


def host_pids(text: str) -> dict[str, int]:
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"launcher \| (\S+) (?:started|restarted) .*?pid (\d+)",
                                                             text)}


@pytest.mark.scenario
@pytest.mark.timeout(400)
def test_lagr_up_open_field_reaches_the_goal_in_lockstep(tmp_path):
    summary_path = tmp_path / "out.json"
    figure_path = tmp_path / "run.png"
    result = subprocess.run(
        ["lagr", "up", "--world", "open_field", "--router", "auto", "--out", str(tmp_path / "run"),
         "--summary", str(summary_path), "--figure", str(figure_path), "--timeout", "150"],
        capture_output=True, text=True, timeout=380)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    summary = json.loads(summary_path.read_text())
    assert SUMMARY_FIELDS <= set(summary), f"missing {SUMMARY_FIELDS - set(summary)}"
    assert summary["outcome"] == "goal" and summary["goal_distance_m"] <= 1.0
    assert summary["collisions"] == 0 and summary["min_clearance_m"] > 0
    assert 24.0 <= summary["path_length_m"] <= 40.0, "a plausible drive to a goal 25 m away"
    assert summary["world"] == "open_field" and summary["mode"] == "feedback" and summary["seed"] == 0
    assert 0.0 <= summary["pose_error_m"]["median"] <= summary["pose_error_m"]["max"] < 1.0, "the pose tracks truth"
    cores = summary["cpu_cores"]
    assert {"sim", "lowlevel", "planner", "eye/left", "eye/right"} <= set(cores), cores
    assert "router" not in cores and "sim started (pid" in result.stdout and "the network's router" in result.stdout, \
        "by default the simulator is the router: no router process"
    assert 0.05 < cores["total"] <= (os.cpu_count() or 2) + 0.1, "the hosts' CPU while the mission ran"
    per_sim = cpu_per_sim_second(summary)  # lagr bench's system.cpu_s_per_sim_s, from this summary
    assert set(per_sim) == set(cores) and per_sim["total"] > 0
    assert abs(per_sim["total"] * summary["real_time_factor"] - cores["total"]) < 1e-9
    assert figure_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "run" / "map.npz").exists(), "the planner saved its map into the run directory"
    out = result.stdout
    assert "outcome: goal" in out and str(figure_path) in out
    assert re.search(r"^planner  \| .*\[planner\] mode feedback", out, re.M), "host logs carry the host's name"
    for pid in host_pids(out).values():
        assert not alive(pid)


@pytest.mark.scenario
@pytest.mark.timeout(300)
@pytest.mark.parametrize("own_router", [False, True], ids=["sim-as-router", "own-router"])
def test_ctrl_c_mid_run_stops_every_process_within_3_s_and_a_killed_host_is_restarted(tmp_path, own_router):
    launcher = Child(["lagr", "up", "--world", "open_field", "--router", "auto", "--out", str(tmp_path),
                      "--timeout", "600", *(["--own-router"] if own_router else [])], name="lagr up")
    try:
        launcher.wait_for_line("all hosts up", 240)
        launcher.wait_for_line("progress |", 60)
        pids = host_pids(launcher.text())
        hosts = {"sim", "lowlevel", "eye/left", "eye/right", "planner"}
        assert set(pids) == (hosts | {"router"} if own_router else hosts)
        os.kill(pids["eye/left"], signal.SIGKILL)  # a crash, as far as the launcher can tell
        launcher.wait_for_line("eye/left restarted", 30)
        pids = host_pids(launcher.text())
        assert all(alive(p) for p in pids.values()), "the restarted eye runs with the rest"
        t0 = time.monotonic()
        os.kill(launcher.proc.pid, signal.SIGINT)  # Ctrl-C reaches only the launcher; it stops the rest
        while any(alive(p) for p in pids.values()) and time.monotonic() - t0 < 10:
            time.sleep(0.05)
        stopped_after = time.monotonic() - t0
        left = [name for name, p in pids.items() if alive(p)]
        assert not left, f"still running after {stopped_after:.1f} s: {left}"
        assert stopped_after <= 3.0, f"stopping took {stopped_after:.1f} s"
        assert launcher.proc.wait(timeout=30) == 130
        assert "outcome: interrupted" in launcher.text()
    finally:
        launcher.stop()


@pytest.mark.scenario
@pytest.mark.timeout(60)
def test_supervisor_restarts_a_crashing_host_with_growing_back_off():
    lines: list[str] = []
    supervisor = Supervisor(lines.append, poll_s=0.02)
    supervisor.start(HostSpec("crasher", [sys.executable, "-c", "print('up'); raise SystemExit(3)"]))
    deadline = time.monotonic() + 30
    while supervisor.restarts("crasher") < 3 and time.monotonic() < deadline:
        time.sleep(0.05)
    supervisor.stop()
    assert supervisor.restarts("crasher") >= 3
    delays = [float(m.group(1)) for m in (re.search(r"restarting in ([\d.]+) s", x) for x in lines) if m]
    assert delays[:3] == [0.5, 1.0, 2.0], lines
    assert any(line.startswith("crasher  | up") for line in lines), "output carries the host's name"


@pytest.mark.scenario
@pytest.mark.timeout(60)
def test_supervisor_stop_kills_a_host_that_ignores_sigterm():
    supervisor = Supervisor(lambda line: None)
    stubborn = ("import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); print('ready', flush=True);"
                " time.sleep(60)")
    child = supervisor.start(HostSpec("stubborn", [sys.executable, "-c", stubborn], restart=False))
    child.wait_for_line("ready", 20)
    t0 = time.monotonic()
    codes = supervisor.stop(grace_s=1.0)
    assert time.monotonic() - t0 < 2.5
    assert codes["stubborn"] == -signal.SIGKILL
    assert not alive(child.proc.pid)


@pytest.mark.parametrize("argv, message", [
    (["--world", "atlantis"], "no world named 'atlantis'"),
    (["--rtf", "-2"], "expected a positive number"),
    (["--mode", "yolo"], "invalid choice"),
    (["--timeout", "nan"], "expected a finite number"),
    (["--connect", "tcp/127.0.0.1:7447", "--own-router"], "--connect joins a router that is there"),
    (["--ros2", "--secure"], "--ros2 with --secure"),
    (["--ros2", "--ros-domain-id", "300"], "expected a whole number from 0 to 232"),
])
@pytest.mark.scenario
def test_lagr_up_rejects_bad_arguments_clearly(argv, message):
    result = subprocess.run(["lagr", "up", *argv], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert message in result.stderr


@pytest.mark.scenario
@pytest.mark.timeout(120)
@pytest.mark.parametrize("own_router", [False, True], ids=["sim-as-router", "own-router"])
def test_lagr_up_on_a_port_in_use_says_so_and_exits(tmp_path, own_router):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        endpoint = f"tcp/127.0.0.1:{taken.getsockname()[1]}"
        result = subprocess.run(["lagr", "up", "--router", endpoint, "--out", str(tmp_path), "--timeout", "5",
                                 *(["--own-router"] if own_router else [])],
                                capture_output=True, text=True, timeout=100)
    assert result.returncode == 4, result.stdout[-2000:] + result.stderr[-2000:]
    out = result.stdout + result.stderr
    assert f"{endpoint}: the port is in use (not by a Zenoh router that answers)" in out and ".rs:" not in out
    assert "--router auto" in out and not host_pids(result.stdout), "said before any host started"


@pytest.mark.scenario
@pytest.mark.timeout(120)
def test_lagr_up_where_a_zenoh_router_listens_suggests_joining_it(tmp_path, router):
    result = subprocess.run(["lagr", "up", "--router", router, "--out", str(tmp_path), "--timeout", "5"],
                            capture_output=True, text=True, timeout=100)
    assert result.returncode == 4, result.stdout[-2000:] + result.stderr[-2000:]
    out = result.stdout + result.stderr
    assert f"{router} is in use by a Zenoh router already: join it with --connect {router}" in out
    assert len([line for line in out.splitlines() if "lagr up:" in line]) == 1 and "Traceback" not in out


@pytest.mark.scenario
@pytest.mark.timeout(400)
def test_lagr_up_runs_the_mission_with_every_host_in_its_own_network_namespace(tmp_path):
    from deploy.netns import namespace_names, unavailable_reason

    reason = unavailable_reason()
    if reason:
        pytest.skip(reason)
    before = set(namespace_names())
    result = subprocess.run(["lagr", "up", "--world", "open_field", "--netns", "--out", str(tmp_path),
                             "--timeout", "150"], capture_output=True, text=True, timeout=380)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    out = result.stdout
    # The router listened on an address that exists only inside its namespace, and the hosts reached it.
    assert re.search(r"listening on tcp/10\.77\.0\.\d+:7447", out), out[-3000:]
    assert "127.0.0.1" not in "".join(line for line in out.splitlines() if "connect" in line.lower())
    assert json.loads((tmp_path / "summary.json").read_text())["outcome"] == "goal"
    assert set(namespace_names()) == before, "the namespaces were removed"
