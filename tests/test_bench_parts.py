"""``lagr bench --only lowlevel_parts``: the instrumented low-level host times each part of its work."""

from __future__ import annotations

import json
import subprocess
import time

import pytest

from bench.lowlevel_parts_host import PARTS, PartTimer


def _spin(seconds: float) -> None:
    end = time.thread_time() + seconds
    while time.thread_time() < end:
        pass


def test_a_part_is_timed_apart_from_the_wrapped_parts_it_calls():
    timer = PartTimer()
    inner = timer.wrap("clock_sample", lambda: _spin(0.02))

    def outer():
        _spin(0.01)
        inner()

    timed_outer = timer.wrap("tick", outer)
    for _ in range(3):
        timed_outer()
    report = timer.report()
    assert report["calls"]["tick"] == 3 and report["calls"]["clock_sample"] == 3
    assert 0.055 <= report["ns"]["clock_sample"] / 1e9 < 0.08
    assert 0.025 <= report["ns"]["tick"] / 1e9 < 0.045  # its own 10 ms a call; with the inner 20, 0.09


@pytest.mark.timeout(120)
def test_the_parts_bench_times_the_running_host(tmp_path):
    out = tmp_path / "figures.json"
    result = subprocess.run(["lagr", "bench", "--only", "lowlevel_parts", "--quick", "--json", str(out)],
                            capture_output=True, text=True, timeout=110)
    assert result.returncode == 0, result.stderr
    figures = {f["name"]: f for f in json.loads(out.read_text())}
    assert set(figures) == {f"lowlevel_parts.{p}" for p in PARTS} | {"lowlevel_parts.all_parts",
                                                                     "lowlevel_parts.zenoh_rx_thread",
                                                                     "machine.probe_ms",
                                                                     "machine.steal_share"}

    def rate(part: str) -> float:
        return float(figures[f"lowlevel_parts.{part}"]["note"].split(" calls/s")[0])

    assert 40 <= rate("tick") <= 60  # 50 Hz of sim time, the simulator at real time
    assert 80 <= rate("clock_sample") <= 120
    assert 300 <= rate("frame_dbc_decode") <= 500  # eight frames a 20 ms cycle, GPS's two at 5 Hz
    assert figures["lowlevel_parts.frame_dbc_decode"]["value"] > 0
    total = figures["lowlevel_parts.all_parts"]
    assert 0 < total["value"] < 1.5 * total["peer_value"]
    rx = figures["lowlevel_parts.zenoh_rx_thread"]
    assert 0 < rx["value"] <= rx["peer_value"] * 1.05  # one thread of the process (clock ticks round)
