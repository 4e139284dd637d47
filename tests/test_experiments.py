"""The experiment machinery: random worlds load and have the opening they
claim, the table aggregates what runs report, finished runs are not run
again, and the vote plot comes from a real recording."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bag.mcap_io import McapSink
from experiments.random_worlds import random_cul_de_sac, write_random_worlds
from experiments.runs import RunSpec, run_one
from experiments.table import markdown, rows
from experiments.vote_plot import vetoed_moment, vote_figure
from lagr.wire import messages
from lagr.wire.keys import Keys
from planner_host.controllers import ACTIONS
from sim_bridge.world import Log, load_world


@pytest.mark.parametrize("seed", range(1, 9))
def test_random_cul_de_sacs_load_and_have_one_opening_too_narrow_for_the_body(seed, tmp_path):
    (path,) = write_random_worlds(tmp_path, [seed])
    world = load_world(str(path))
    description = random_cul_de_sac(seed)["description"]
    gap = float(description.split(" m opening")[0].rsplit(" ", 1)[1])
    assert 0.6 <= gap < 0.9, "wide enough for the planner's 0.6 m circle, too narrow for body + margin"
    assert world.distance_to_obstacles(0.0, 0.0) > 1.0, "the start is clear"
    closed_end = max(o.end[0] if isinstance(o, Log) else o.x for o in world.obstacles)
    assert world.goal[0] > closed_end + 5, "the goal lies beyond the closed end"


def summary(world="w", mode="feedback", outcome="goal", t=50.0, length=20.0, fb=3, collisions=0):
    return {"world": world, "mode": mode, "outcome": outcome, "sim_time_s": t, "path_length_m": length,
            "feedback_points": fb, "collisions": collisions, "min_clearance_m": 0.2}


def test_table_counts_outcomes_and_takes_medians_over_the_right_runs():
    table = rows([summary(t=40), summary(t=60), summary(outcome="stuck", t=90),
                  summary(mode="planner-only", outcome="collision", collisions=1)])
    feedback = next(r for r in table if r["mode"] == "feedback")
    assert feedback["runs"] == 3 and math.isclose(feedback["goal_pct"], 66.7)
    assert feedback["median_time_to_goal_s"] == 50.0, "time to goal over the runs that reached it"
    assert feedback["stuck_runs"] == 1 and feedback["collision_runs"] == 0
    assert next(r for r in table if r["mode"] == "planner-only")["collision_runs"] == 1
    assert "| w | feedback | 3 | 66.7 % |" in markdown(table)


def test_a_finished_run_is_not_run_again(tmp_path):
    spec = RunSpec("cul_de_sac", "cul_de_sac", "feedback", 0, tmp_path / "run")
    spec.out.mkdir()
    spec.summary_path.write_text(json.dumps(summary()))
    result = run_one(spec)  # would take a minute if it ran lagr up
    assert result["resumed"] is True and result["outcome"] == "goal"


def test_vote_plot_finds_the_moment_the_plan_is_vetoed(tmp_path):
    keys = Keys()
    recording = tmp_path / "votes.mcap"
    sink = McapSink(recording)
    n = len(ACTIONS)
    for i, vetoed_plan in enumerate([False, False, True, False]):
        vetoes = np.zeros(2 * n, bool)
        if vetoed_plan:
            vetoes[n + n // 2] = True  # the safety controller vetoes straight ahead
        votes = messages.default(
            "lagr_msgs/msg/Votes", header=messages.header(i * 0.1), angles=ACTIONS.astype(np.float32),
            controllers=["follow plan", "avoid"], votes=np.full(2 * n, 0.5, np.float32), vetoes=vetoes,
            total=np.ones(n, np.float32), vetoed=vetoes[n:].copy(), chosen=n // 2 + 3, plan_direction=0.0,
            plan_vetoed=vetoed_plan)
        sink.write(keys.votes(), "lagr_msgs/msg/Votes", messages.encode(votes), int(i * 1e8))
    sink.close()
    t, v = vetoed_moment(recording)
    assert v.plan_vetoed and abs(t - 0.2) < 1e-6
    figure = vote_figure(recording, tmp_path / "votes.png", "test")
    assert figure.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.scenario
def test_experiment_rejects_unknown_modes_and_worlds():
    import subprocess

    bad = subprocess.run(["lagr", "experiment", "paper", "--modes", "yolo"], capture_output=True, text=True,
                         timeout=60)
    assert bad.returncode == 2 and "unknown mode" in bad.stderr
    worse = subprocess.run(["lagr", "experiment", "suite", "--worlds", "atlantis", "--random-worlds", "0"],
                           capture_output=True, text=True, timeout=60)
    assert worse.returncode == 2 and "atlantis" in worse.stderr


def test_pose_drift_is_the_change_of_the_pose_error_over_the_lag(tmp_path, capsys):
    from experiments import pose_drift

    keys = Keys()
    recording = tmp_path / "run.mcap"
    sink = McapSink(recording)
    for i in range(300):  # 30 s at 10 Hz; the believed pose drifts 0.01 m/s east of the truth
        t = i * 0.1
        truth = messages.default("lagr_msgs/msg/SimTruth", header=messages.header(t, "map"), x=0.5 * t, y=1.0)
        odom = messages.default("nav_msgs/msg/Odometry", header=messages.header(t, "map"))
        odom.pose.pose.position.x, odom.pose.pose.position.y = 0.51 * t, 1.0
        sink.write(keys.truth("state"), "lagr_msgs/msg/SimTruth", messages.encode(truth), int(t * 1e9))
        sink.write(keys.odom(), "nav_msgs/msg/Odometry", messages.encode(odom), int(t * 1e9))
    sink.close()
    row = pose_drift.summarise(recording, [10.0, 40.0])
    assert row["p95_10s"] == pytest.approx(0.10, abs=0.005)
    assert row["max_error_m"] == pytest.approx(0.299, abs=0.005)
    assert math.isnan(row["p95_40s"]), "the run is shorter than the lag"
    assert pose_drift.main([str(recording), "--lags", "10"]) == 0
    assert "| 0.10 |" in capsys.readouterr().out

    _rejects_an_empty_recording(pose_drift.main, tmp_path, capsys, "needs <ns>/lowlevel/odom")


def _rejects_an_empty_recording(main, tmp_path, capsys, message: str) -> None:
    """A recording without what the tool reads is a usage error (exit 2) that says what it needs."""
    empty = tmp_path / "empty.mcap"
    McapSink(empty).close()
    with pytest.raises(SystemExit) as exit_info:
        main([str(empty)])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


def test_turn_coast_measures_how_far_a_stopped_turn_carries_on(tmp_path, capsys):
    from experiments import turn_coast

    keys = Keys()
    recording = tmp_path / "run.mcap"
    sink = McapSink(recording)
    yaw = 0.0
    for i in range(200):  # 2 s at 100 Hz: a 1.2 rad/s turn, told to stop at 1.0 s, slows at 3 rad/s²
        t = i * 0.01
        rate = 1.2 if t < 1.1 else max(0.0, 1.2 - 3.0 * (t - 1.1))  # 0.1 s before it starts to slow
        yaw += rate * 0.01
        truth = messages.default("lagr_msgs/msg/SimTruth", header=messages.header(t, "map"), yaw=yaw, omega=rate)
        sink.write(keys.truth("state"), "lagr_msgs/msg/SimTruth", messages.encode(truth), int(t * 1e9))
        if i % 10 == 0:
            cmd = messages.default("geometry_msgs/msg/TwistStamped", header=messages.header(t, "base_link"))
            cmd.twist.angular.z = 1.2 if t < 1.0 else 0.0
            sink.write(keys.cmd(), "geometry_msgs/msg/TwistStamped", messages.encode(cmd), int(t * 1e9))
    sink.close()
    found = turn_coast.coasts(*turn_coast.read_run(recording))
    assert len(found) == 1, "one stop, however many stop commands follow it"
    expected = 1.2 * 0.1 + 1.2 ** 2 / (2 * 3.0)  # 0.36 rad
    assert found[0].time_s == pytest.approx(1.0) and found[0].angle == pytest.approx(expected, abs=0.03)
    assert turn_coast.main([str(recording)]) == 0
    out = capsys.readouterr().out
    assert "1 stopped or reversed turns" in out and "| 1-1.5 rad/s | 1 |" in out

    _rejects_an_empty_recording(turn_coast.main, tmp_path, capsys, "needs <ns>/sim/truth/state")


@pytest.mark.scenario
@pytest.mark.timeout(700)
def test_two_missions_at_once_are_each_the_same_run_as_alone(tmp_path, feedback_mission):
    import subprocess

    from tests.helpers.cul_de_sac import COURSE

    result = subprocess.run(["lagr", "experiment", "paper", "--runs", "2", "--modes", "feedback", "--jobs", "2",
                             "--out", str(tmp_path)], capture_output=True, text=True, timeout=680)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    assert "running: cul_de_sac feedback seed 0; cul_de_sac feedback seed 1" in result.stdout or \
        "running: cul_de_sac feedback seed 1; cul_de_sac feedback seed 0" in result.stdout, "both at once"
    beside = json.loads((tmp_path / "cul_de_sac" / "feedback" / "seed-0" / "summary.json").read_text())
    assert {k: beside[k] for k in COURSE} == {k: feedback_mission[k] for k in COURSE}, "seed 0 as when alone"
    other = json.loads((tmp_path / "cul_de_sac" / "feedback" / "seed-1" / "summary.json").read_text())
    assert other["seed"] == 1 and other["outcome"] in ("goal", "collision", "stuck", "timeout")
