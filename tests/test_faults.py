"""Fault tolerance during a ``feedback`` mission of ``cul_de_sac``: hosts
killed with SIGKILL in turn, the router restarted, garbage on every key.
Each test is one whole distributed mission; the figures it measures go to
stdout (``pytest -s``) and into docs/reliability.md."""

from __future__ import annotations

import json

import pytest

from deploy.processes import Child, python_module
from tests.helpers.cul_de_sac import COURSE
from tests.helpers.mission import Mission


def _report(rows: list[tuple[str, float, float, float | None, float]]) -> str:
    lines = ["fault | at (sim s) | speed then (m/s) | vehicle stopped after (s) | host's output back after (s)",
             "---|---|---|---|---"]
    lines += [f"kill -9 {h} | {t:.1f} | {v:.2f} | {'-' if d is None else f'{d:.2f}'} | {r:.1f}"
              for h, t, v, d, r in rows]
    return "\n".join(lines)


@pytest.mark.scenario
@pytest.mark.timeout(1200)
def test_each_host_killed_in_turn_the_vehicle_stops_the_host_comes_back_and_the_mission_completes(tmp_path):
    mission = Mission(tmp_path, "--timeout", "400")
    try:
        mission.wait_moving()
        # the planner has saved its map (every 5 s of wall time: at rtf 2.5, 8 s of sim time was not enough)
        mission.wait_sim(8.0)
        mission.wait_for_file("map.npz")
        report = []
        for host, settle in (("planner", 10.0), ("eye/left", 6.0), ("eye/right", 6.0), ("lowlevel", 10.0)):
            mission.wait_moving(0.6)  # kill it while the robot drives: stopping then means something
            speed = mission.truth[-1][3]
            t = mission.kill(host)
            assert mission.launcher.wait_for_line(f"{host} restarted", 60)
            mission.wait_sim(t + 1.5)
            # a dead eye does not stop the vehicle: the planner drives on its map, vetoes and all
            delay = None if host.startswith("eye") else mission.stop_delay(t, planner_commands=host == "planner")
            recovered = mission.recovered_after(host, t)
            report.append((host, t, speed, delay, recovered))
            if delay is not None:
                # the vehicle rolls on at its last set-point until the watchdog: brake from the fastest it got
                peak = max(abs(s[3]) for s in list(mission.truth) if t - 0.2 <= s[0] <= t + 0.5)
                bound = mission.notice_and_brake_bound(peak)
                assert delay <= bound, f"after {host} died the vehicle took {delay:.2f} s to stop from " \
                    f"{peak:.2f} m/s; the watchdog and the vehicle's own braking allow {bound:.2f} s"
            mission.wait_sim(mission.sim_time + settle)
            if mission.launcher.proc.poll() is not None:
                break
        summary = mission.finish()
    finally:
        mission.close()
    text = mission.launcher.text()
    print("\n" + _report(report))
    print(f"outcome {summary['outcome']} after {summary['sim_time_s']} s sim, collisions {summary['collisions']}")
    assert len(report) == 4, "the mission ended before every host had been killed"
    assert "restored the map" in text, "the planner came back with its map"
    assert "restored the pose filter" in text, "the low-level host came back with its pose"
    assert summary["outcome"] == "goal", mission.explain(summary)
    assert summary["collisions"] == 0
    assert all(summary["restarts"].get(h, 0) >= 1 for h in ("planner", "eye/left", "eye/right", "lowlevel"))


@pytest.mark.scenario
@pytest.mark.timeout(900)
def test_garbage_on_every_key_during_the_mission_kills_no_host_and_changes_nothing(tmp_path, feedback_mission):
    """Every garbage message is dropped before it can touch a host's state: the mission under garbage is
    the same lock-step run, to the last bit, as the one without (``feedback_mission``)."""
    mission = Mission(tmp_path, "--timeout", "300", "--no-restart")
    fuzz = Child(python_module("experiments.fuzz", "--connect", mission.router, "--rate", "150"), name="fuzz")
    try:
        mission.wait_moving()
        summary = mission.finish()
    finally:
        fuzz.stop()
        mission.close()
    print(fuzz.text().strip().splitlines()[-1] if fuzz.text().strip() else "fuzz: no output")
    assert summary["outcome"] == "goal", mission.explain(summary)
    assert summary["collisions"] == 0
    assert summary["restarts"] == {}, "no host died (and --no-restart would have left it dead)"
    assert "exited with code" not in mission.launcher.text()
    counters = summary["host_counters"]
    assert all(counters[h]["malformed"] > 0 for h in ("sim", "lowlevel", "planner", "eye/left", "eye/right"))
    assert {k: summary[k] for k in COURSE} == {k: feedback_mission[k] for k in COURSE}, \
        "garbage changed the course: " + mission.explain(summary)


@pytest.mark.scenario
@pytest.mark.timeout(900)
def test_the_router_restarts_every_host_reconnects_and_the_mission_resumes(tmp_path):
    mission = Mission(tmp_path, "--timeout", "300", "--own-router")  # a router process to kill, as on the robot
    try:
        mission.wait_moving()
        t = mission.kill("router")
        mission.launcher.wait_for_line("router restarted", 60)
        mission.wait_sim(t + 5.0)  # the launcher's own session reconnected too: truth flows again
        back = {host: mission.recovered_after(host, t) for host in ("planner", "lowlevel", "eye/left")}
        summary = mission.finish()
    finally:
        mission.close()
    print(f"router killed at {t:.1f} s sim; outputs heard again after " +
          ", ".join(f"{h} {s:.1f} s" for h, s in back.items()))
    assert summary["outcome"] == "goal", mission.explain(summary)
    assert summary["collisions"] == 0
    assert set(summary["restarts"]) == {"router"}, "no host had to be restarted: they reconnected by themselves"


@pytest.mark.scenario
@pytest.mark.timeout(900)
def test_an_eye_losing_its_link_for_5_s_crashes_nothing_and_its_data_flows_again(tmp_path):
    import re
    import subprocess
    import time

    from deploy.netns import unavailable_reason

    reason = unavailable_reason()
    if reason:
        pytest.skip(reason)
    launcher = Child(["lagr", "up", "--world", "cul_de_sac", "--netns", "--out", str(tmp_path), "--timeout", "300",
                      "--record", str(tmp_path / "run.mcap")], name="lagr up")
    try:
        launcher.wait_for_line("progress |", 240)
        prefix = re.search(r"network namespaces (\S+)-\*", launcher.text()).group(1)
        eye_ns = f"{prefix}-eye-left"
        subprocess.run(["ip", "-n", eye_ns, "link", "set", "eth0", "down"], check=True)
        down_at = time.monotonic()
        time.sleep(5.0)  # the fault itself: five seconds without a link
        subprocess.run(["ip", "-n", eye_ns, "link", "set", "eth0", "up"], check=True)
        up_at = time.monotonic()
        assert launcher.proc.wait(timeout=600) == 0, launcher.text()[-3000:]
    finally:
        launcher.stop()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["outcome"] == "goal" and summary["collisions"] == 0, summary
    assert summary["restarts"] == {}, "nothing crashed"
    from bag.mcap_io import read_messages
    from lagr.wire.keys import Keys

    terrain = [m.log_time_ns / 1e9 for m in read_messages(tmp_path / "run.mcap") if m.key == Keys().terrain("left")]
    # the link went down at the first progress line, seconds into the run: terrain near the end is after it
    assert terrain and terrain[-1] >= summary["sim_time_s"] - 5.0, "the eye's terrain flows again after the link"
    print(f"link down for {up_at - down_at:.1f} s wall; eye/left terrain messages: {len(terrain)}")
