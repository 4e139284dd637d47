"""docs/performance.md's table of figures against the base is what the recorded ``lagr bench --base`` runs
make (``tools/performance_page.py``): no figure there is typed by hand."""

from __future__ import annotations

from tools import performance_page


def test_the_page_s_table_is_what_the_recorded_runs_make():
    runs = performance_page.load_runs()
    assert runs, "docs/performance/ holds the runs the table is made from"
    current = performance_page.PAGE.read_text()
    assert performance_page.page_with(current, performance_page.table(runs)) == current, \
        "docs/performance.md is not current: run python3 -m tools.performance_page"


def test_a_ratio_target_is_judged_the_right_way_round():
    assert performance_page._meets("system.rtf_lockstep", 1.2, "≥ 2") == "≥ 2, not met"
    assert performance_page._meets("sim.render_ms", 0.3, "≤ 0.33") == "≤ 0.33, met"
    assert performance_page._meets("system.peak_rss_mb", 0.9, "–") == "–"
