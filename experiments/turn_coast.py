"""How far the robot keeps turning after it is told to stop, from recordings.

The vetoes judge an action as "turn in place to it, then drive" from where the
robot stands. The real body does not stop turning when the arbiter says so:
the command waits for a drive frame, the low-level computer ramps the wheels,
the motors lag. Each time a command asks to stop or reverse a turn of at least
``--min-rate`` (the body's true yaw rate, from ``<ns>/sim/truth/state``, read
here for evaluation only; commands from ``<ns>/planner/cmd``), this measures
the *coast*: how far the body turned on in the same direction until its turn
ended (or it was asked for again: that stop is left out). It prints the coasts by yaw rate
and the delay and deceleration of the model ``coast = ω·delay + ω²/(2·decel)``
fitted to them.

    lagr experiment coast experiments-out/paper/cul_de_sac/*/seed-*/run.mcap
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bag.mcap_io import NotMcap, read_messages
from lagr.hosting.argtypes import positive
from lagr.wire import messages

TRUTH, TWIST = "lagr_msgs/msg/SimTruth", "geometry_msgs/msg/TwistStamped"
BINS = ((0.5, 1.0), (1.0, 1.5), (1.5, math.inf))  # rad/s


class NoTurns(ValueError):
    """A recording without the simulator's truth and the planner's commands."""


@dataclass
class Coast:
    time_s: float  # when the command came
    yaw_rate: float  # the body's, then (rad/s, signed)
    angle: float  # how far it turned on (rad, same sign)


def coasts(truth: np.ndarray, commands: np.ndarray, min_rate: float = 0.5) -> list[Coast]:
    """Coasts from ``truth`` rows (t, yaw, yaw rate) and ``commands`` rows (t, commanded yaw rate), both by time."""
    found: list[Coast] = []
    if len(truth) < 2:
        return found
    yaw = np.unwrap(truth[:, 1])
    for k, (t, asked) in enumerate(commands):
        i = int(np.searchsorted(truth[:, 0], t))
        if i >= len(truth):
            break
        rate = truth[i, 2]
        if abs(rate) < min_rate or asked * rate > 0:  # not turning, or told to go on turning
            continue
        if k == 0 or commands[k - 1, 1] * rate <= 0:  # not the first command of this stop
            continue
        # the turn ends when the body's rate falls to a tenth, changes sign, or a command resumes it
        resumed = next((c[0] for c in commands[k + 1:] if c[1] * rate > 0), math.inf)
        j = i
        while j + 1 < len(truth) and truth[j + 1, 0] <= resumed and truth[j, 2] * rate > 0.01 * rate * rate:
            j += 1
        if truth[j, 0] < resumed or j + 1 >= len(truth):
            found.append(Coast(float(t), float(rate), float(yaw[j] - yaw[i])))
    return found


def fit(found: Sequence[Coast]) -> tuple[float, float]:
    """Least-squares delay (s) and deceleration (rad/s²) of coast = ω·delay + ω²/(2·decel)."""
    w = np.array([abs(c.yaw_rate) for c in found])
    a = np.array([abs(c.angle) for c in found])
    (delay, inverse), *_ = np.linalg.lstsq(np.stack([w, w * w / 2], axis=1), a, rcond=None)
    return float(delay), float(1.0 / inverse) if inverse > 0 else math.inf


def read_run(path: Path) -> tuple[np.ndarray, np.ndarray]:
    truth, commands = [], []
    for m in read_messages(path):
        if m.typename == TRUTH:
            d = messages.decode(m.data, TRUTH)
            truth.append((messages.seconds(d.header.stamp), d.yaw, d.omega))
        elif m.typename == TWIST and m.key.endswith("/planner/cmd"):
            d = messages.decode(m.data, TWIST)
            commands.append((messages.seconds(d.header.stamp), d.twist.angular.z))
    if len(truth) < 2 or not commands:
        raise NoTurns(f"{path}: needs <ns>/sim/truth/state and <ns>/planner/cmd "
                      f"({len(truth)} truth samples and {len(commands)} commands recorded)")
    return np.array(truth), np.array(commands)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="lagr experiment coast", description=__doc__.split("\n\n")[0])
    p.add_argument("recordings", nargs="+", type=Path, help="run.mcap files of runs (lagr up --record)")
    p.add_argument("--min-rate", type=positive, default=0.5, metavar="RAD_S",
                   help="only turns at least this fast (default 0.5 rad/s)")
    args = p.parse_args(argv)
    found: list[Coast] = []
    for path in args.recordings:
        try:
            found += coasts(*read_run(path), args.min_rate)
        except (OSError, NotMcap, NoTurns) as exc:
            p.error(str(exc))
    print(f"{len(found)} stopped or reversed turns in {len(args.recordings)} recording(s)")
    print("| yaw rate | turns | median coast | 90th percentile | largest |")
    print("|---|---|---|---|---|")
    for lo, hi in BINS:
        deg = [math.degrees(abs(c.angle)) for c in found if lo <= abs(c.yaw_rate) < hi]
        if deg:
            label = f"{lo:g}-{hi:g} rad/s" if math.isfinite(hi) else f"≥ {lo:g} rad/s"
            print(f"| {label} | {len(deg)} | {np.median(deg):.1f}° | {np.percentile(deg, 90):.1f}° | {max(deg):.1f}° |")
    if len(found) >= 2:
        delay, decel = fit(found)
        print(f"fitted: coast = ω·{delay:.3f} s + ω²/(2·{decel:.2f} rad/s²)")
    return 0
