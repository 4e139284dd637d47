"""A benchmark figure and the statistics the benchmarks quote (medians, tails)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass


@dataclass
class Figure:
    """One measured number, with its target and, where one exists, a peer's."""

    name: str
    value: float
    unit: str
    target: str = ""  # e.g. "<= 0.5"
    peer: str = ""
    peer_value: float | None = None
    note: str = ""

    @property
    def ratio(self) -> float | None:
        if self.peer_value in (None, 0):
            return None
        return self.value / self.peer_value

    @property
    def meets(self) -> bool | None:
        if not self.target:
            return None
        op, bound = self.target.split()
        return {"<=": self.value <= float(bound), ">=": self.value >= float(bound)}[op]

    def as_dict(self) -> dict:
        data = asdict(self)
        data["ratio"] = self.ratio
        data["meets"] = self.meets
        return data


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    if not ordered:
        return float("nan")
    index = min(len(ordered) - 1, max(0, round(q * (len(ordered) - 1))))
    return ordered[index]


def median_ms(func: Callable[[], object], repeat: int, warmup: int = 3) -> float:
    """Median wall time of ``func`` in milliseconds."""
    for _ in range(warmup):
        func()
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        samples.append((time.perf_counter() - start) * 1e3)
    return statistics.median(samples)
