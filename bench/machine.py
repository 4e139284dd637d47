"""How fast the machine is right now: a fixed piece of CPU work, timed around every suite.

The virtual machines these benchmarks run on change speed by two to three times
within minutes (docs/lowlevel.md), so a figure means little without the speed
it was measured at. ``probe_ms()`` times a small, fixed mix of the hosts' kind
of work — a least-squares plane through 20 000 points in NumPy and a loop of
Python arithmetic and dictionary updates — and ``lagr bench`` runs it before
the first suite and after each, as ``machine.probe_ms`` (the median, each
probe in its note). Compare a figure with another only at similar probes.
"""

from __future__ import annotations

import numpy as np

from bench.figures import median_ms

_POINTS = np.random.default_rng(0).normal(size=(20_000, 3)) * (4.0, 4.0, 0.05)
_REPEATS = 15


def _work() -> float:
    centred = _POINTS - _POINTS.mean(axis=0)
    _, _, vt = np.linalg.svd(centred.T @ centred)
    counts: dict[int, float] = {}
    total = 0.0
    for i in range(20_000):
        total += (i % 7) * 0.5
        counts[i & 63] = total
    return float(vt[-1, 2]) + counts[0]


def probe_ms(repeats: int = _REPEATS) -> float:
    """Median wall time (ms) of the fixed work, after one untimed run."""
    return median_ms(_work, repeats, warmup=1)
