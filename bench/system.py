"""The whole robot: how fast a full mission runs in lock-step, and its memory.

``system.rtf_lockstep``: sim seconds per wall second of a full ``feedback``
run of ``cul_de_sac`` in lock-step (every host acknowledging every 10 ms
tick), start-up not counted. ``system.wall_s_per_run``: the wall time of that
run from ``lagr up`` to the summary. ``system.peak_rss_mb``: the hosts' peak
resident memory (VmHWM) added up — an upper bound on the peak of the sum.
"""

from __future__ import annotations

import json
import subprocess
import tempfile
import time
from pathlib import Path

from bench.figures import Figure


def run(quick: bool = False) -> list[Figure]:
    with tempfile.TemporaryDirectory(prefix="lagr-bench-system-") as tmp:
        t0 = time.monotonic()
        result = subprocess.run(["lagr", "up", "--world", "cul_de_sac", "--mode", "feedback", "--router", "auto",
                                 "--quiet", "--out", tmp, "--timeout", "200"], capture_output=True, text=True,
                                timeout=1200)
        wall = time.monotonic() - t0
        summary_path = Path(tmp) / "summary.json"
        if not summary_path.exists():
            raise RuntimeError(f"lagr up wrote no summary (exit {result.returncode}): {result.stdout[-600:]}")
        s = json.loads(summary_path.read_text())
    peaks = s.get("peak_rss_mb", {})
    hosts = ", ".join(f"{k} {v:.0f}" for k, v in peaks.items() if k != "total")
    note = f"cul_de_sac feedback, lock-step: {s['outcome']} after {s['sim_time_s']:.0f} s sim"
    return [
        Figure("system.rtf_lockstep", s["real_time_factor"], "x", ">= 3", note=note),
        Figure("system.wall_s_per_run", wall, "s", note=note + " (start-up, run, stop, summary and figure)"),
        Figure("system.peak_rss_mb", peaks.get("total", 0.0), "MB", note=f"per host: {hosts}"),
    ]
