"""Real-time scheduling for a host: every thread of the process at one SCHED_FIFO priority.

A robot's low-level computer runs its control loop at a real-time priority, so
a command or a CAN frame is handled as soon as it arrives instead of waiting
for the scheduler to get round to it. ``--rt-priority N`` (1–99; 0, the
default, leaves the host as it is) puts the host's threads in Linux's
``SCHED_FIFO`` class at priority N before it opens its Zenoh session, so
Zenoh's receive and send threads, which a session starts later, inherit it.
Threads that already run (the maths libraries' pools, started on import) are
moved too.

It needs root or the ``CAP_SYS_NICE`` capability: ``AmbientCapabilities=
CAP_SYS_NICE`` in a systemd unit, ``cap_add: [SYS_NICE]`` in Docker Compose.
A host that asked for it and cannot have it stops with a clear message rather
than run slower than its operator believes.

Linux keeps 5 % of each second for ordinary tasks (``kernel.sched_rt_runtime_us``),
so a runaway real-time thread cannot lock the machine up.
"""

from __future__ import annotations

import os
import resource

MAX_PRIORITY = 99
_TASKS = "/proc/self/task"
_CAP_SYS_NICE = 23


class RealtimeError(RuntimeError):
    """The process could not be given the real-time priority it asked for."""


def parse_priority(text: str) -> int:
    """An ``--rt-priority`` value: an integer from 0 (off) to 99."""
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"expected an integer from 0 to {MAX_PRIORITY}, got {text!r}") from None
    if not 0 <= value <= MAX_PRIORITY:
        raise ValueError(f"expected an integer from 0 (off) to {MAX_PRIORITY}, got {value}")
    return value


def _threads() -> list[int]:
    try:
        return [int(tid) for tid in os.listdir(_TASKS)]
    except OSError:
        return [0]  # no /proc: the calling thread, which the threads it starts inherit from


def _schedule_every_thread(policy: int, priority: int) -> None:
    param = os.sched_param(priority)
    for tid in _threads():
        try:
            os.sched_setscheduler(tid, policy, param)
        except ProcessLookupError:
            continue  # a thread that ended since the listing


def set_priority(priority: int) -> None:
    """Every thread of this process, and every thread it starts, in SCHED_FIFO at ``priority``."""
    if priority == 0:
        return
    if not hasattr(os, "SCHED_FIFO"):
        raise RealtimeError("real-time priority needs Linux (os.SCHED_FIFO is not available here)")
    if not 1 <= priority <= os.sched_get_priority_max(os.SCHED_FIFO):
        raise RealtimeError(f"real-time priority {priority} is outside 1..{os.sched_get_priority_max(os.SCHED_FIFO)}")
    try:
        _schedule_every_thread(os.SCHED_FIFO, priority)
    except PermissionError:
        raise RealtimeError(
            f"cannot run at real-time priority {priority}: not permitted. It needs root or the "
            "CAP_SYS_NICE capability (systemd: AmbientCapabilities=CAP_SYS_NICE; Docker: "
            "cap_add: [SYS_NICE]); or leave out --rt-priority"
        ) from None


def reset() -> None:
    """Every thread of this process back to the ordinary scheduling (SCHED_OTHER)."""
    if not hasattr(os, "SCHED_OTHER"):
        return
    _schedule_every_thread(os.SCHED_OTHER, 0)


def permitted() -> bool:
    """Whether this process may ask for a real-time priority: CAP_SYS_NICE, or an RLIMIT_RTPRIO above 0.

    (A container may still refuse it: then :func:`set_priority` says so.)
    """
    if not hasattr(os, "SCHED_FIFO"):
        return False
    try:
        with open("/proc/self/status") as status:
            caps = next(int(line.split()[1], 16) for line in status if line.startswith("CapEff:"))
    except (OSError, StopIteration, ValueError):
        caps = 0
    return bool(caps >> _CAP_SYS_NICE & 1) or resource.getrlimit(resource.RLIMIT_RTPRIO)[0] > 0


def describe() -> str:
    """This thread's scheduling, as a status shows it: ``fifo 50`` or ``other``."""
    if not hasattr(os, "sched_getscheduler"):
        return "unknown"
    policy = os.sched_getscheduler(0)
    if policy == getattr(os, "SCHED_FIFO", None):
        return f"fifo {os.sched_getparam(0).sched_priority}"
    if policy == getattr(os, "SCHED_RR", None):
        return f"rr {os.sched_getparam(0).sched_priority}"
    return "other"
