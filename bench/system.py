"""The whole robot: how fast a full mission runs in lock-step, and its memory.

``system.rtf_lockstep``: sim seconds per wall second of a full ``feedback``
run of ``cul_de_sac`` in lock-step (every host acknowledging every 10 ms
tick), start-up not counted, as ``lagr up`` runs it (the simulator is the
network's router); its peer, the same missions with a router process of their
own (``--own-router``, the robot's topology), run in turn with them, so both
see the same spells of a noisy machine. ``system.wall_s_per_run``: the wall time of that
run from ``lagr up`` to the summary. ``system.peak_rss_mb``: the hosts' peak
resident memory (VmHWM) added up — an upper bound on the peak of the sum.
``system.cpu_cores``: the cores all hosts used together while the mission ran
(their CPU seconds over the wall seconds from the first tick): below the
machine's cores, lock-step waits on latency, not on CPU.
``system.cpu_s_per_sim_s``: the hosts' CPU seconds per sim second, which
bounds the real-time factor at the machine's cores divided by it however
little anything waits (the note gives that ceiling and each host's share).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from bench.figures import Figure
from bench.machine import spinning_cores

RUNS = 3


def _one_run(own_router: bool = False) -> tuple[dict, float]:
    with tempfile.TemporaryDirectory(prefix="lagr-bench-system-") as tmp:
        t0 = time.monotonic()
        argv = ["lagr", "up", "--world", "cul_de_sac", "--mode", "feedback", "--router", "auto", "--quiet",
                "--out", tmp, "--timeout", "200", *(["--own-router"] if own_router else [])]
        result = subprocess.run(argv, capture_output=True, text=True, timeout=1200)
        wall = time.monotonic() - t0
        summary_path = Path(tmp) / "summary.json"
        if not summary_path.exists():
            raise RuntimeError(f"lagr up wrote no summary (exit {result.returncode}): {result.stdout[-600:]}")
        return json.loads(summary_path.read_text()), wall


def _free_running_lag(busy: int) -> dict:
    """The summary of a free-running cul_de_sac feedback mission at RTF 1 beside ``busy`` spinning processes."""
    with spinning_cores(busy), tempfile.TemporaryDirectory(prefix="lagr-bench-lag-") as tmp:
        argv = ["lagr", "up", "--world", "cul_de_sac", "--mode", "feedback", "--rtf", "1", "--router", "auto",
                "--quiet", "--out", tmp, "--timeout", "200"]
        subprocess.run(argv, capture_output=True, text=True, timeout=1200)
        path = Path(tmp) / "summary.json"
        return json.loads(path.read_text()) if path.exists() else {}


def cpu_per_sim_second(summary: dict) -> dict[str, float]:
    """Each host's CPU seconds per sim second of a mission's summary (its cores over its real-time factor)."""
    rtf = summary.get("real_time_factor") or 0.0
    cores = summary.get("cpu_cores", {})
    return {host: value / rtf for host, value in cores.items()} if rtf > 0 else {}


def run(quick: bool = False) -> list[Figure]:
    # One run is noisy on a shared machine (±0.2 in the real-time factor, and 2.5x between spells an hour
    # apart): the median of three, each next to a run with a router of its own (order swapped each round).
    runs, peers = [], []
    for i in range(1 if quick else RUNS):
        for own_router in ((False, True) if i % 2 == 0 else (True, False)):
            (peers if own_router else runs).append(_one_run(own_router))
    peer_rtfs = [s["real_time_factor"] for s, _ in peers]
    summaries = [s for s, _ in runs]
    rtfs = [s["real_time_factor"] for s in summaries]
    walls = [w for _, w in runs]
    starts = [s["startup_s"] for s in summaries if isinstance(s.get("startup_s"), (int, float))]
    peaks = max((s.get("peak_rss_mb", {}) for s in summaries), key=lambda p: p.get("total", 0.0))
    hosts = ", ".join(f"{k} {v:.0f}" for k, v in peaks.items() if k != "total")
    outcomes = ", ".join(f"{s['outcome']} after {s['sim_time_s']:.0f} s" for s in summaries)
    note = f"cul_de_sac feedback, lock-step, median of {len(runs)}: {outcomes}; rtf " + \
        ", ".join(f"{r:.2f}" for r in rtfs)
    cores = [s.get("cpu_cores", {}).get("total", 0.0) for s in summaries]
    busiest = max(summaries, key=lambda s: s.get("cpu_cores", {}).get("total", 0.0)).get("cpu_cores", {})
    per_sim = [cpu_per_sim_second(s) for s in summaries]
    cpu_per_sim = statistics.median(p.get("total", 0.0) for p in per_sim)
    middle = min(per_sim, key=lambda p: abs(p.get("total", 0.0) - cpu_per_sim))
    ceiling = (os.cpu_count() or 1) / cpu_per_sim if cpu_per_sim > 0 else float("inf")
    # the reaction time needs free-running missions, a minute and a half of wall time each: not in --quick
    lags = {} if quick else {busy: _free_running_lag(busy) for busy in (0, 2)}
    lag_figures = []
    for busy, summary in lags.items():
        lag = summary.get("lag_ms") or {}
        if "p50" in lag:
            suffix = "" if busy == 0 else "_busy"
            lag_figures.append(Figure(f"system.lag_ms{suffix}", lag["p50"], "ms", peer="p95", peer_value=lag.get("p95"),
                                      note=f"free-running at RTF 1{' beside 2 spinning processes' if busy else ''}: "
                                           f"a pair's exposure to the first command that saw its terrain, median; "
                                           f"the run: {summary.get('outcome')} after {summary.get('sim_time_s')} s"))
    return [
        *lag_figures,
        Figure("system.rtf_lockstep", statistics.median(rtfs), "x", ">= 3", peer="router process of its own",
               peer_value=statistics.median(peer_rtfs),
               note=note + "; with a router of its own " + ", ".join(f"{r:.2f}" for r in peer_rtfs)),
        Figure("system.cpu_s_per_sim_s", cpu_per_sim, "s",
               note=f"rtf ceiling on {os.cpu_count()} cores {ceiling:.2f}; median run, per host: " +
               ", ".join(f"{k} {v:.3f}" for k, v in middle.items() if k != "total")),
        Figure("system.cpu_cores", statistics.median(cores), "cores",
               note=f"of {os.cpu_count()}; " + ", ".join(f"{c:.2f}" for c in cores) + "; busiest run, per host: " +
               ", ".join(f"{k} {v:.2f}" for k, v in busiest.items() if k != "total")),
        Figure("system.wall_s_per_run", statistics.median(walls), "s",
               note="start-up, run, stop, summary and figure; " + ", ".join(f"{w:.0f}" for w in walls)),
        Figure("system.peak_rss_mb", peaks.get("total", 0.0), "MB", note=f"largest run, per host: {hosts}"),
        *([Figure("system.startup_s", statistics.median(starts), "s", "<= 3",
                  note="lagr up: launch to all hosts up, on a machine that has run it before; " +
                       ", ".join(f"{v:.1f}" for v in starts))] if starts else []),
    ]
