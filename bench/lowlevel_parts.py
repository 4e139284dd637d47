"""Where the low-level host's CPU goes, part by part (``lagr bench --only lowlevel_parts``).

The host runs as in ``lowlevel.cpu_share`` (against the simulator at real time on the sim clock,
commands at 10 Hz) but with a timing wrapper round each part of its work
(``bench.lowlevel_parts_host``): per part its share of a core, from its calls' thread CPU apart from
the wrapped parts they call, with calls a second and microseconds a call in the note. The wrappers
cost microseconds of their own, so the parts add up to a little more than the host uses unwrapped;
two figures set their sum, and the CPU of Zenoh's receiving thread that runs them, against the
whole process's (the rest: Zenoh receiving and sending, and the callbacks' way in); that figure's note
also says how often a second each of the host's threads was woken (Session 22: one thread a sample
heard). docs/lowlevel.md, Session 19, reads one run.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from bench import lowlevel
from bench.figures import Figure
from bench.lowlevel_parts_host import PARTS


def run(quick: bool = False) -> list[Figure]:
    with tempfile.TemporaryDirectory(prefix="lagr-bench-parts-") as tmp:
        out = Path(tmp) / "parts.json"
        threads: dict[str, float] = {}
        wakeups: dict[str, float] = {}
        process = lowlevel._cpu_share(3.0 if quick else 15.0, host_module=("bench.lowlevel_parts_host", str(out)),
                                      threads=threads, wakeups=wakeups)
        report = json.loads(out.read_text())
    span = report["span_s"]
    if span <= 0:
        raise RuntimeError("the instrumented host timed no part of its work")
    figures = []
    for part in PARTS:
        calls, ns = report["calls"][part], report["ns"][part]
        figures.append(Figure(f"lowlevel_parts.{part}", ns / 1e9 / span, "cores",
                              note=f"{calls / span:.1f} calls/s, {ns / max(calls, 1) / 1e3:.1f} us a call"))
    python = sum(report["ns"].values()) / 1e9 / span
    figures.append(Figure("lowlevel_parts.all_parts", python, "cores", peer="the whole process", peer_value=process,
                          note="the parts added up; peer: the instrumented host's CPU over the same run"))
    busiest = sorted(threads.items(), key=lambda item: -item[1])
    # The receive work runs in zenoh's application runtime (lagr.session.RUNTIME_DEFAULT), or in its
    # receive pool under a ZENOH_RUNTIME of the user's: the busiest of their threads is the one.
    receiving = next(((name, share) for name, share in busiest if name.startswith(("app-", "rx-"))), ("none", 0.0))
    figures.append(Figure("lowlevel_parts.zenoh_rx_thread", receiving[1], "cores", peer="the whole process",
                          peer_value=process,
                          note=f"Zenoh's receiving thread ({receiving[0]}), which runs every callback and, on the sim "
                               "clock, the tick; threads: "
                               + ", ".join(f"{name} {share:.4f}" for name, share in busiest if share > 0)
                               + "; woken a second: "
                               + ", ".join(f"{name} {n:.0f}" for name, n in sorted(wakeups.items(), key=lambda i: -i[1])
                                           if n >= 1)))
    return figures
