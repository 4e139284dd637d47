"""How fast the machine is right now: a fixed piece of CPU work, timed around every suite.

The virtual machines these benchmarks run on change speed by two to three times
within minutes (docs/lowlevel.md), so a figure means little without the speed
it was measured at. ``probe_ms()`` times a small, fixed mix of the hosts' kind
of work — a least-squares plane through 20 000 points in NumPy and a loop of
Python arithmetic and dictionary updates — and ``lagr bench`` runs it before
the first suite and after each, as ``machine.probe_ms`` (the median, each
probe in its note). Compare a figure with another only at similar probes.

Speed is not all a virtual machine changes: the hypervisor also takes our
cores away for a while (Linux counts it as *steal* time in ``/proc/stat``),
and a command that arrives meanwhile waits. ``cpu_times()`` and
``steal_share()`` measure that share of the machine's CPU time over a
stretch; ``lagr bench`` prints it per suite as ``machine.steal_share``, and
the low-level latency figures quote it for their own runs: the low-level
host's command-to-frame outliers follow it (docs/lowlevel.md).
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bench.figures import median_ms


@contextmanager
def spinning_cores(count: int) -> Iterator[None]:
    """``count`` processes spinning at the ordinary priority while the block runs: the load a free-running
    mission, the low-level host's latency and the clock agreement are measured (and tested) beside."""
    spinners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(count)]
    try:
        yield
    finally:
        for spinner in spinners:
            spinner.kill()
            spinner.wait()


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


@dataclass(frozen=True)
class CpuTimes:
    """The machine's CPU time so far, all cores, in clock ticks: ``total`` and the part of it ``steal``."""

    total: int
    steal: int


def parse_proc_stat(text: str) -> CpuTimes:
    """The ``cpu`` line of ``/proc/stat``: user nice system idle iowait irq softirq steal [guest ...].

    Guest time is already inside user and nice, so it is not added again. ValueError if there is no
    such line or it is too short to say (kernels before 2.6.11 had no steal column).
    """
    for line in text.splitlines():
        fields = line.split()
        if fields and fields[0] == "cpu":
            if len(fields) < 9:
                raise ValueError(f"/proc/stat's cpu line has no steal column: {line!r}")
            ticks = [int(f) for f in fields[1:9]]
            return CpuTimes(total=sum(ticks), steal=ticks[7])
    raise ValueError("/proc/stat has no cpu line")


def cpu_times(path: Path = Path("/proc/stat")) -> CpuTimes | None:
    """The machine's CPU times now, or None where there is no /proc/stat to read (not Linux)."""
    try:
        return parse_proc_stat(path.read_text())
    except (OSError, ValueError):
        return None


def steal_share(before: CpuTimes | None, after: CpuTimes | None) -> float | None:
    """The share of the machine's CPU time between two readings that the hypervisor took (0 on bare metal)."""
    if before is None or after is None or after.total <= before.total:
        return None
    return (after.steal - before.steal) / (after.total - before.total)


@dataclass
class StealTally:
    """The hypervisor's share of CPU time over the stretches measured under each name, added up:
    ``with tally.measure("rt"): ...`` as often as wanted, then ``tally.share("rt")``."""

    read: Callable[[], CpuTimes | None] = cpu_times
    _ticks: dict[str, tuple[int, int]] = field(default_factory=dict)  # name -> (steal, total)

    @contextmanager
    def measure(self, name: str) -> Iterator[None]:
        before = self.read()
        try:
            yield
        finally:
            after = self.read()
            if before is not None and after is not None:
                steal, total = self._ticks.get(name, (0, 0))
                self._ticks[name] = (steal + after.steal - before.steal, total + after.total - before.total)

    def share(self, name: str) -> float | None:
        steal, total = self._ticks.get(name, (0, 0))
        return steal / total if total > 0 else None

    def describe(self, *names: str) -> str:
        """``"steal (the hypervisor's share of CPU time) rt 2.1 %, default 0.4 %"`` for the names
        measured; "" if none was."""
        parts = [f"{name} {share * 100:.1f} %" for name in names if (share := self.share(name)) is not None]
        return "steal (the hypervisor's share of CPU time) " + ", ".join(parts) if parts else ""
