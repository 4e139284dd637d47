"""``python3 -m tools.paired``: the host's CPU in a git revision's checkout and the working
tree at once — its refusals, and one real round of the same code on both sides."""

from __future__ import annotations

import re
import subprocess

import pytest

from tools import paired


def _worktrees() -> str:
    return subprocess.run(["git", "-C", str(paired.ROOT), "worktree", "list"], capture_output=True, text=True).stdout


def test_a_round_count_below_one_is_refused(capsys):
    with pytest.raises(SystemExit) as exit_info:
        paired.main(["--rounds", "0"])
    assert exit_info.value.code == 2
    assert "--rounds: expected a whole number of at least 1" in capsys.readouterr().err


@pytest.mark.scenario
def test_a_revision_git_does_not_know_is_named_and_leaves_no_worktree(capsys):
    before = _worktrees()
    assert paired.main(["--base", "no-such-revision-anywhere", "--rounds", "1"]) == 2
    assert "cannot check out 'no-such-revision-anywhere'" in capsys.readouterr().err
    after = _worktrees()
    assert after == before


@pytest.mark.scenario
@pytest.mark.timeout(180)
def test_one_round_of_the_same_code_measures_both_hosts_and_removes_its_checkout(capsys):
    before = _worktrees()
    assert paired.main(["--base", "HEAD", "--rounds", "1", "--seconds", "3"]) == 0
    out = capsys.readouterr().out
    round_line = re.search(r"round 1: base (\S+)  tree (\S+)  ratio (\S+)", out)
    assert round_line, out
    base, tree, ratio = map(float, round_line.groups())
    assert 0 < base < 1 and 0 < tree < 1  # a host at 50 Hz, not an idle or a spinning process
    # the shares are printed to 4 places and the ratio, of the unrounded shares, to 3: the ratio
    # of the printed shares may differ from it by their rounding (CI once: 1.053 against 1.0541)
    rounding = tree / base * (0.5e-4 / base + 0.5e-4 / tree) + 0.5e-3
    assert ratio == pytest.approx(tree / base, abs=rounding)
    assert "median: base" in out
    after = _worktrees()
    assert after == before
