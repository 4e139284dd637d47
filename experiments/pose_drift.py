"""How far the robot's pose drifts against what it saw a while ago, from recordings.

A map cell is drawn with the pose of the moment the cameras saw it; the
controllers use it later with the pose of that later moment. What matters is
not the pose error itself but how much it changes in between: the relative
drift ``|e(t + lag) - e(t)|``, where ``e`` is the low-level host's pose
(``<ns>/lowlevel/odom``) minus the simulator's truth (``<ns>/sim/truth/state``,
read here for evaluation only). The vetoes' age-grown margin
(docs/planner.md) is sized from these figures.

    lagr experiment drift experiments-out/paper/cul_de_sac/*/seed-*/run.mcap
"""

from __future__ import annotations

import argparse
import math
import statistics
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from bag.mcap_io import NotMcap, read_messages
from lagr.wire import messages

ODOM, TRUTH = "nav_msgs/msg/Odometry", "lagr_msgs/msg/SimTruth"


class NoPoses(ValueError):
    """A recording without both the low-level pose and the simulator's truth."""


def pose_errors(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and position errors (N×2, m) of the recorded pose against truth."""
    odom: list[tuple[float, float, float]] = []
    truth: list[tuple[float, float, float]] = []
    for m in read_messages(path):
        if m.typename == ODOM and m.key.endswith("/lowlevel/odom"):
            d = messages.decode(m.data, ODOM)
            odom.append((messages.seconds(d.header.stamp), d.pose.pose.position.x, d.pose.pose.position.y))
        elif m.typename == TRUTH:
            d = messages.decode(m.data, TRUTH)
            truth.append((messages.seconds(d.header.stamp), d.x, d.y))
    if len(odom) < 2 or len(truth) < 2:
        raise NoPoses(f"{path}: needs <ns>/lowlevel/odom and <ns>/sim/truth/state "
                      f"({len(odom)} poses and {len(truth)} truth samples recorded)")
    est, ref = np.array(odom), np.array(truth)
    order = np.argsort(est[:, 0], kind="stable")
    est = est[order]
    # the pose the robot believed at each truth sample: the newest one not after it
    i = np.clip(np.searchsorted(est[:, 0], ref[:, 0], side="right") - 1, 0, len(est) - 1)
    return ref[:, 0], est[i, 1:] - ref[:, 1:]


def drift(times: np.ndarray, errors: np.ndarray, lag: float) -> np.ndarray:
    """|e(t + lag) - e(t)| for every sample with a sample ``lag`` seconds later."""
    j = np.searchsorted(times, times + lag)
    ok = j < len(times)
    return np.hypot(*(errors[j[ok]] - errors[ok]).T) if ok.any() else np.zeros(0)


def summarise(path: Path, lags: Sequence[float]) -> dict:
    times, errors = pose_errors(path)
    row: dict = {"run": str(path), "max_error_m": float(np.hypot(*errors.T).max())}
    for lag in lags:
        d = drift(times, errors, lag)
        row[f"p95_{lag:g}s"] = float(np.percentile(d, 95)) if len(d) else math.nan
        row[f"max_{lag:g}s"] = float(d.max()) if len(d) else math.nan
    return row


def lags_arg(text: str) -> list[float]:
    try:
        lags = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: comma-separated seconds, e.g. 5,10,20") from None
    if not lags or any(not math.isfinite(v) or v <= 0 for v in lags):
        raise argparse.ArgumentTypeError("lags must be positive seconds")
    return lags


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="lagr experiment drift", description=__doc__.split("\n\n")[0])
    p.add_argument("recordings", nargs="+", type=Path, help="run.mcap files of runs (lagr up --record)")
    p.add_argument("--lags", type=lags_arg, default=[5.0, 10.0, 20.0, 40.0],
                   help="seconds between the two poses compared (default 5,10,20,40)")
    args = p.parse_args(argv)
    rows = []
    for path in args.recordings:
        try:
            rows.append(summarise(path, args.lags))
        except (OSError, NotMcap, NoPoses) as exc:
            p.error(str(exc))
    columns = ["max_error_m"] + [f"{k}_{lag:g}s" for lag in args.lags for k in ("p95", "max")]

    def cell(value: float) -> str:
        return "–" if not math.isfinite(value) else f"{value:.2f}"  # a run shorter than the lag

    def over_runs(how, column: str) -> float:
        values = [r[column] for r in rows if math.isfinite(r[column])]
        return how(values) if values else math.nan

    print("| run | " + " | ".join(columns) + " |")
    print("|---" * (len(columns) + 1) + "|")
    for row in rows:
        print(f"| {row['run']} | " + " | ".join(cell(row[c]) for c in columns) + " |")
    if len(rows) > 1:
        print("| **median** | " + " | ".join(cell(over_runs(statistics.median, c)) for c in columns) + " |")
        print("| **worst** | " + " | ".join(cell(over_runs(max, c)) for c in columns) + " |")
    return 0
