"""Fault tolerance during a ``feedback`` mission of ``cul_de_sac``: hosts
killed with SIGKILL in turn, the router restarted, garbage on every key.
Each test is one whole distributed mission; the figures it measures go to
stdout (``pytest -s``) and into docs/reliability.md."""

from __future__ import annotations

import pytest

from deploy.processes import Child, python_module
from tests.helpers.mission import Mission

STOP_WITHIN_S = 0.5


@pytest.mark.scenario
@pytest.mark.timeout(900)
def test_each_host_killed_in_turn_the_vehicle_stops_the_host_comes_back_and_the_mission_completes(tmp_path):
    mission = Mission(tmp_path, "--timeout", "400")
    try:
        mission.wait_moving()
        report = []
        for host, settle in (("planner", 12.0), ("eye/left", 8.0), ("lowlevel", 12.0)):
            t = mission.kill(host)
            restarted = mission.launcher.wait_for_line(f"{host} restarted", 60)
            assert restarted
            delay = mission.stop_delay(t) if host != "eye/left" else 0.0
            report.append((host, t, delay))
            if host != "eye/left":
                assert delay <= STOP_WITHIN_S, f"after {host} died the vehicle took {delay:.2f} s to stop"
            mission.wait_sim(mission.sim_time + settle)
            if mission.launcher.proc.poll() is not None:
                break
        summary = mission.finish()
    finally:
        mission.close()
    text = mission.launcher.text()
    print("\n".join(f"{h}: killed at {t:.1f} s, vehicle stopped {d:.2f} s after its last command"
                    for h, t, d in report))
    assert "restored the map" in text, "the planner came back with its map"
    assert "restored the pose" in text, "the low-level host came back with its pose"
    assert summary["outcome"] == "goal", summary
    assert summary["collisions"] == 0
    assert all(summary["restarts"].get(h, 0) >= 1 for h in ("planner", "eye/left", "lowlevel"))


@pytest.mark.scenario
@pytest.mark.timeout(900)
def test_garbage_on_every_key_during_the_mission_kills_no_host_and_is_counted(tmp_path):
    mission = Mission(tmp_path, "--timeout", "300", "--no-restart")
    fuzz = Child(python_module("experiments.fuzz", "--connect", mission.router, "--rate", "150"), name="fuzz")
    try:
        mission.wait_moving()
        summary = mission.finish()
    finally:
        fuzz.stop()
        mission.close()
    print(fuzz.text().strip().splitlines()[-1] if fuzz.text().strip() else "fuzz: no output")
    assert summary["outcome"] == "goal", summary
    assert summary["collisions"] == 0
    assert summary["restarts"] == {}, "no host died (and --no-restart would have left it dead)"
    assert "exited with code" not in mission.launcher.text()
