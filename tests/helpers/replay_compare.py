"""Comparing a planner's recorded outputs with a re-run's (paths and votes)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bag.mcap_io import read_messages
from lagr.wire import messages
from lagr.wire.keys import Keys

KEYS = Keys()


@dataclass
class PathAgreement:
    matched: int
    median_m: float
    p90_m: float


@dataclass
class VoteAgreement:
    matched: int
    agree_fraction: float


def _timed(path: Path, key: str, typename: str) -> list[tuple[float, object]]:
    return [(m.log_time_ns / 1e9, messages.decode(m.data, typename)) for m in read_messages(path) if m.key == key]


def _nearest(series: list[tuple[float, object]], t: float) -> tuple[float, object]:
    times = np.array([s[0] for s in series])
    i = int(np.argmin(np.abs(times - t)))
    return series[i]


def _points(path_msg) -> np.ndarray:
    return np.array([(p.pose.position.x, p.pose.position.y) for p in path_msg.poses], float).reshape(-1, 2)


def path_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Mean of both directed mean nearest-point distances between two polylines' points."""
    d = np.hypot(a[:, None, 0] - b[None, :, 0], a[:, None, 1] - b[None, :, 1])
    return float(0.5 * (d.min(axis=1).mean() + d.min(axis=0).mean()))


def compare_paths(recorded: Path, rerun: Path, max_dt: float = 0.3) -> PathAgreement:
    old = [(t, p) for t, p in _timed(recorded, KEYS.path(), "nav_msgs/msg/Path") if len(p.poses)]
    new = [(t, p) for t, p in _timed(rerun, KEYS.path(), "nav_msgs/msg/Path") if len(p.poses)]
    distances = []
    for t, msg in new:
        if not old:
            break
        t_old, old_msg = _nearest(old, t)
        if abs(t_old - t) <= max_dt:
            distances.append(path_distance(_points(msg), _points(old_msg)))
    if not distances:
        return PathAgreement(0, math.inf, math.inf)
    return PathAgreement(len(distances), float(np.median(distances)), float(np.percentile(distances, 90)))


def compare_votes(recorded: Path, rerun: Path, max_dt: float = 0.06, tolerance_deg: float = 10.0) -> VoteAgreement:
    old = _timed(recorded, KEYS.votes(), "lagr_msgs/msg/Votes")
    new = _timed(rerun, KEYS.votes(), "lagr_msgs/msg/Votes")
    agree = matched = 0
    for t, msg in new:
        if not old:
            break
        t_old, old_msg = _nearest(old, t)
        if abs(t_old - t) > max_dt:
            continue
        matched += 1
        if msg.chosen < 0 or old_msg.chosen < 0:
            agree += int(msg.chosen == old_msg.chosen)
            continue
        diff = math.remainder(float(msg.angles[msg.chosen]) - float(old_msg.angles[old_msg.chosen]), 2 * math.pi)
        agree += int(abs(math.degrees(diff)) <= tolerance_deg)
    return VoteAgreement(matched, agree / matched if matched else 0.0)
