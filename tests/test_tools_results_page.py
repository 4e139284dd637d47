"""tools/results_page: the check compares runs by mode and seed, column by column, and fills every placeholder."""

from __future__ import annotations

import json

from tools import results_page


def run(mode: str, seed: int, **changes) -> dict:
    summary = {"world": "cul_de_sac", "mode": mode, "seed": seed, "outcome": "goal", "sim_time_s": 80.0,
               "path_length_m": 40.0, "feedback_points": 2, "min_clearance_m": 0.27, "collisions": 0}
    return {**summary, **changes}


def test_the_check_says_which_runs_are_the_same():
    table = [run("feedback", 0), run("feedback", 1), run("planner-only", 0, outcome="collision")]
    check = [run("feedback", 0), run("feedback", 1, sim_time_s=80.02), run("planner-only", 0, outcome="collision"),
             run("feedback", 7)]
    text, same, compared = results_page.check_table(table, check)
    assert (same, compared) == (2, 3)
    rows = text.splitlines()[2:]
    assert rows[0].startswith("| planner-only | 0 | collision") and rows[0].endswith("| yes |")
    assert rows[2].startswith("| feedback | 1 |") and rows[2].endswith("| no |")
    assert rows[3].endswith("| (not in the table) |")


def test_the_page_fills_every_placeholder(tmp_path):
    for name, runs in (("paper", [run(m, s) for m in (*results_page.PAPER_MODES, "pessimistic") for s in (0, 1)]),
                       ("suite", [run("feedback", 0, world="forest")]),
                       ("check", [run(m, 0) for m in results_page.PAPER_MODES])):
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.json").write_text(json.dumps(runs))
    text = results_page.page(tmp_path / "paper", tmp_path / "suite", tmp_path / "check", "abc1234", "def5678")
    assert "{{" not in text and "abc1234" in text and "def5678" in text
    assert "| cul_de_sac | pessimistic | 2 |" in text and "| forest | feedback | 1 |" in text
    assert "4 of 4 runs the same in every column." in text
