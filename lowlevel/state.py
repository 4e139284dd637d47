"""The low-level host's last pose on disk, so a restarted host carries on.

Written atomically ten times a second (wall time) while the pose is known. A host
started with ``--state-file`` that finds a recent file begins from that pose
instead of ``--initial-pose``: after a crash the supervisor restarts it within
a second or two, the vehicle has stopped meanwhile (its CAN watchdog), so the
saved pose is still near where the robot is.

The file holds the whole pose filter, not just the pose: a restart that
forgot the learnt GPS bias and gyro bias would meet the next GPS fixes as
news and let them drag the pose by the bias (up to a metre or two). With it go
the encoder counts the filter had reached: the vehicle keeps counting while
the host is down, so the restarted host's first encoder frame says how far the
robot coasted and turned before its watchdog stopped it (a turn of 0.3 rad
left out had put the pose 2 m off within 15 m).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path


@dataclass
class SavedState:
    pose: tuple[float, float, float]
    datum: tuple[float, float] | None
    time_s: float
    filter: dict | None = None  # PoseFilter.snapshot(), when the file has it
    ticks: tuple[int, int] | None = None  # the encoder counts that go with the filter


def save_state(path: Path, pose: tuple[float, float, float], datum: tuple[float, float] | None,
               time_s: float, filter_snapshot: dict | None = None, ticks: tuple[int, int] | None = None) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps({"pose": list(pose), "datum": list(datum) if datum else None, "time_s": time_s,
                               "filter": filter_snapshot, "ticks": list(ticks) if ticks else None}))
    os.replace(tmp, path)  # a crash mid-write leaves the previous state


def load_state(path: Path) -> SavedState | None:
    """The saved state, or None when there is none or it cannot be used."""
    try:
        data = json.loads(path.read_text())
        pose = tuple(float(v) for v in data["pose"])
        datum = tuple(float(v) for v in data["datum"]) if data.get("datum") else None
        time_s = float(data.get("time_s", 0.0))
        snapshot = data.get("filter")
        if snapshot is not None and not isinstance(snapshot, dict):
            snapshot = None
        ticks = data.get("ticks")
        ticks = (int(ticks[0]), int(ticks[1])) if isinstance(ticks, list) and len(ticks) == 2 else None
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if len(pose) != 3 or not all(math.isfinite(v) for v in pose) or (datum is not None and len(datum) != 2):
        return None
    return SavedState(pose, datum, time_s, snapshot, ticks)  # type: ignore[arg-type]
