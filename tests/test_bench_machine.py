"""``bench.machine``: how much of the machine's CPU time a hypervisor took, read from ``/proc/stat``."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from bench.machine import CpuTimes, StealTally, cpu_times, parse_proc_stat, steal_share
from bench.runner import steal_figure

# user nice system idle iowait irq softirq steal guest guest_nice
PROC_STAT = """cpu  3376668 620470 935300 4790721 12886 0 81149 1206013 17 0
cpu0 1600786 318234 452037 2497627 3188 0 38660 599460 0 0
intr 123 0 0
"""


def test_the_cpu_line_gives_total_and_steal_without_counting_guest_time_twice():
    times = parse_proc_stat(PROC_STAT)
    assert times.steal == 1206013
    assert times.total == 3376668 + 620470 + 935300 + 4790721 + 12886 + 0 + 81149 + 1206013


@pytest.mark.parametrize("text", ["", "intr 1 2 3\n", "cpu  1 2 3 4\n", "cpu  1 2 3 4 5 6 7 x\n"])
def test_a_stat_without_a_usable_cpu_line_is_refused(text):
    with pytest.raises(ValueError):
        parse_proc_stat(text)


def test_an_unreadable_stat_is_no_reading(tmp_path):
    assert cpu_times(tmp_path / "missing") is None
    (tmp_path / "stat").write_text("cpu  1 2\n")
    assert cpu_times(tmp_path / "stat") is None


def test_the_share_is_stolen_ticks_over_all_ticks_between_two_readings():
    assert steal_share(CpuTimes(1000, 10), CpuTimes(1400, 110)) == pytest.approx(0.25)
    assert steal_share(CpuTimes(1000, 10), CpuTimes(1000, 10)) is None  # no time passed: no share
    assert steal_share(None, CpuTimes(1, 0)) is None


def test_a_tally_adds_up_the_stretches_of_each_name():
    readings = iter([CpuTimes(0, 0), CpuTimes(100, 10), CpuTimes(500, 10), CpuTimes(800, 70),
                     CpuTimes(900, 70), CpuTimes(1000, 70)])
    tally = StealTally(read=lambda: next(readings))
    with tally.measure("rt"):
        pass
    with tally.measure("rt"):  # the gap between the two stretches (100 -> 500) is not counted
        pass
    with tally.measure("default"):
        pass
    assert tally.share("rt") == pytest.approx(70 / 400)
    assert tally.share("default") == 0.0
    assert tally.share("never") is None
    assert tally.describe("rt", "never", "default") == (
        "steal (the hypervisor's share of CPU time) rt 17.5 %, default 0.0 %")
    assert StealTally(read=lambda: None).describe("rt") == ""


def test_the_bench_figure_names_the_most_stolen_suite():
    figure = steal_figure([("codec", CpuTimes(0, 0), CpuTimes(100, 1)),
                           ("lowlevel", CpuTimes(100, 1), CpuTimes(300, 41))])
    assert figure.value == pytest.approx(41 / 300)
    assert figure.peer == "most, in lowlevel" and figure.peer_value == pytest.approx(0.2)
    assert "codec 1.0 %" in figure.note and "lowlevel 20.0 %" in figure.note
    assert steal_figure([("codec", None, None)]) is None
    assert steal_figure([]) is None


@pytest.mark.skipif(not Path("/proc/stat").exists(), reason="Linux only")
def test_the_machine_reading_moves_forward_with_time():
    before = cpu_times()
    end = time.monotonic() + 0.2
    while time.monotonic() < end:  # busy, so the machine's ticks move on even on one core
        pass
    after = cpu_times()
    assert before is not None and after is not None
    assert after.total > before.total and after.steal >= before.steal
    share = steal_share(before, after)
    assert share is not None and 0.0 <= share <= 1.0
