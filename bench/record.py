"""Recording figures: does ``lagr record`` keep up, and how big is a run?

``record.dropped`` / ``record.drop_ratio``: a whole ``lagr up`` run free-running
as fast as the stack goes (``--rtf 8``: the simulator runs flat out and the
realised factor is quoted), recorded with ``--record``. The simulator's own
streams are periodic in sim time — the clock every tick, ground truth every
other tick, each camera stream at 4 Hz — so the messages it sent are known
from the first and last stamp of each stream, and every missing stamp in the
recording is a dropped message.

``record.mb_per_min``: file size per sim minute of a typical run (the
cul-de-sac mission in lock-step, every message, ZSTD chunks).
"""

from __future__ import annotations

import json
import subprocess
import tempfile
from collections import defaultdict
from pathlib import Path

from bag.mcap_io import read_messages
from bench.figures import Figure
from lagr.wire import messages
from lagr.wire.keys import Keys

KEYS = Keys()
PERIODIC = {  # key -> (type, period s)
    KEYS.clock(): ("rosgraph_msgs/msg/Clock", 0.01),
    KEYS.truth("state"): ("lagr_msgs/msg/SimTruth", 0.02),
    KEYS.stereo("left"): ("lagr_msgs/msg/StereoPair", 0.25),
    KEYS.stereo("right"): ("lagr_msgs/msg/StereoPair", 0.25),
    KEYS.truth("left/depth"): ("sensor_msgs/msg/Image", 0.25),
    KEYS.truth("right/depth"): ("sensor_msgs/msg/Image", 0.25),
}


def stamp_of(msg) -> float:
    return messages.seconds(msg.clock if hasattr(msg, "clock") else msg.header.stamp)


def periodic_counts(path: Path) -> tuple[int, int]:
    """(sent, recorded) over the simulator's periodic streams, from their stamps."""
    stamps: dict[str, set[int]] = defaultdict(set)
    for m in read_messages(path):
        if m.key in PERIODIC:
            typename, period = PERIODIC[m.key]
            stamps[m.key].add(round(stamp_of(messages.decode(m.data, typename)) / period))
    sent = recorded = 0
    for ticks in stamps.values():
        sent += max(ticks) - min(ticks) + 1
        recorded += len(ticks)
    return sent, recorded


def run_mission(out: Path, *args: str, timeout_s: float = 900) -> dict:
    recording = out / "run.mcap"
    out.mkdir(parents=True, exist_ok=True)
    result = subprocess.run(["lagr", "up", "--router", "auto", "--quiet", "--out", str(out), "--record", str(recording),
                    *args], capture_output=True, text=True, timeout=timeout_s)
    if not (out / "summary.json").exists():
        raise RuntimeError(f"lagr up wrote no summary (exit {result.returncode}): {result.stdout[-800:]}")
    summary = json.loads((out / "summary.json").read_text())
    summary["size_mb"] = recording.stat().st_size / 1e6
    summary["recording"] = recording
    return summary


def run(quick: bool = False) -> list[Figure]:
    figures = []
    with tempfile.TemporaryDirectory(prefix="lagr-bench-record-") as tmp:
        fast = run_mission(Path(tmp) / "fast", "--world", "open_field", "--rtf", "8", "--timeout", "40")
        sent, recorded = periodic_counts(fast["recording"])
        dropped = sent - recorded
        note = (f"lagr up open_field --rtf 8 (realised RTF {fast['real_time_factor']:.2f}), {sent} periodic "
                f"simulator messages sent, {recorded} recorded")
        figures.append(Figure("record.dropped", dropped, "msgs", "<= 0", note=note))
        figures.append(Figure("record.drop_ratio", dropped / max(1, sent), "", "<= 0", note=note))
        if quick:
            typical = fast
            where = "open_field --rtf 8"
        else:
            typical = run_mission(Path(tmp) / "typical", "--world", "cul_de_sac", "--timeout", "120")
            where = "cul_de_sac feedback, lock-step"
        per_min = typical["size_mb"] / max(1e-9, typical["sim_time_s"] / 60.0)
        figures.append(Figure("record.mb_per_min", per_min, "MB/sim-min",
                              note=f"{where}: {typical['size_mb']:.0f} MB for {typical['sim_time_s']:.0f} s sim, "
                                   "every message (4 camera streams at 320x240 dominate), ZSTD"))
    return figures
