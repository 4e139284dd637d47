"""``lagr bench --base REV``: a revision and the working tree measured alternately in one run, as ratios."""

from __future__ import annotations

import json
import subprocess

import pytest

from bench import against_base


@pytest.mark.scenario
@pytest.mark.timeout(600)
def test_the_codec_suite_against_head_gives_a_ratio_per_figure_and_leaves_no_worktree(tmp_path):
    out = tmp_path / "ratios.json"
    result = subprocess.run(["lagr", "bench", "--only", "codec", "--quick", "--base", "HEAD", "--rounds", "3",
                             "--json", str(out)], capture_output=True, text=True, timeout=580)
    assert result.returncode == 0, result.stderr[-3000:]
    compared = json.loads(out.read_text())
    names = {c["name"] for c in compared}
    assert any(name.startswith("codec.") for name in names) and "machine.probe_ms" in names
    for c in compared:
        assert len(c["base"]) == len(c["new"]) == 3
        assert len(c["ratios"]) == sum(1 for b in c["base"] if b), "a ratio for every round with a base figure"
    codec = [c for c in compared if c["name"].startswith("codec.")]
    assert all(0.2 < c["ratio_median"] < 5 for c in codec), "the same code on both sides: ratios near 1"
    assert "ratio new/base" in result.stdout and result.stderr.count("lagr bench --base: round") == 6
    order = [line.split(", ")[1].split(" ")[0] for line in result.stderr.splitlines()
             if line.startswith("lagr bench --base: round")]
    assert order == ["base", "new", "new", "base", "base", "new"], "the order swaps every round"
    worktrees = subprocess.run(["git", "-C", str(against_base.ROOT), "worktree", "list"], capture_output=True,
                               text=True, timeout=30).stdout
    assert "lagr-bench-base-" not in worktrees


@pytest.mark.scenario
def test_a_revision_that_is_not_there_is_one_line():
    with pytest.raises(against_base.BaseRunError) as refused:
        against_base.run("no-such-revision-anywhere", ["codec"], 3, True)
    assert str(refused.value).startswith("'no-such-revision-anywhere' is not a revision of the checkout at")


def test_a_figure_s_peer_is_compared_as_a_figure_of_its_own():
    compared: dict[str, against_base.Compared] = {}
    for side, value, peer in (("base", 36.0, 20.0), ("new", 30.0, 20.5)):
        against_base._record(compared, side, {"name": "eye.pair_ms", "unit": "ms", "value": value,
                                              "peer": "SGBM alone", "peer_value": peer})
    against_base._record(compared, "new", {"name": "eye.rss_mb", "unit": "MB", "value": None})
    assert sorted(compared) == ["eye.pair_ms", "eye.pair_ms (SGBM alone)"]
    assert compared["eye.pair_ms"].ratios == [30.0 / 36.0]
    assert compared["eye.pair_ms (SGBM alone)"].ratios == [20.5 / 20.0]


@pytest.mark.scenario
@pytest.mark.timeout(300)
def test_a_base_run_stopped_by_sigterm_removes_its_worktree():
    import signal

    from deploy.processes import Child

    def worktrees() -> str:
        return subprocess.run(["git", "-C", str(against_base.ROOT), "worktree", "list"], capture_output=True,
                              text=True).stdout

    bench = Child(["lagr", "bench", "--only", "codec", "--quick", "--base", "HEAD"], name="bench")
    try:
        bench.wait_for_line("round 1/3", 120)  # the worktree is there once the first round starts
        assert "lagr-bench-base-" in worktrees()
        bench.signal(signal.SIGTERM)
        bench.proc.wait(timeout=60)
    finally:
        bench.stop()
    assert "lagr-bench-base-" not in worktrees(), "the base's worktree was left behind"
