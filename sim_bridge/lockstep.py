"""The simulator's side of lock-step: sim time advances one tick only once
every participating host has finished the previous one.

Hosts announce participation with a liveliness token under
``<ns>/lockstep/member/<host>`` and answer on ``<ns>/lockstep/done/<host>``
with the tick's stamp in nanoseconds and ``next``, the earliest sim time they
need a tick again: the simulator waits for a host only at ticks at or after
its ``next``, so a 4 Hz host costs four round trips a second, not a hundred. A host
whose token disappears (it stopped or crashed) is dropped at once; one that
stays but stops answering is named in a warning after ``warn_after_s`` and
dropped after ``drop_after_s`` of wall time, so the simulation never hangs
silently. A dropped host that answers again is taken back.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import Counter

import zenoh

from lagr.hosting.session import in_arrival_order
from lagr.wire import messages
from lagr.wire.keys import Keys

log = logging.getLogger("sim")


class LockstepCoordinator:
    def __init__(self, session: zenoh.Session, keys: Keys, warn_after_s: float = 2.0, drop_after_s: float = 10.0):
        self.keys = keys
        self.warn_after_s = warn_after_s
        self.drop_after_s = drop_after_s
        self._cond = threading.Condition()
        self.members: set[str] = set()
        self.dropped: set[str] = set()
        self._next: dict[str, int] = {}  # host -> the sim time (ns) it needs a tick again
        self.malformed = 0
        self.waited_s = 0.0
        self._waits: dict[str, list[float]] = {}  # wall seconds each host held up each tick it held up
        # wall seconds each host held up the ticks at each 10 ms phase of the 100 ms (x.x0 ... x.x9)
        self._phase_waits: Counter[tuple[str, int]] = Counter()
        self._liveliness = session.liveliness().declare_subscriber(
            keys.lockstep_member_all(), self._on_member, history=True
        )
        self._acks = session.declare_subscriber(keys.lockstep_done_all(), in_arrival_order(self._on_done))

    def _on_member(self, sample: zenoh.Sample) -> None:
        host = self.keys.host_from_member(str(sample.key_expr))
        with self._cond:
            if sample.kind == zenoh.SampleKind.PUT:
                if host not in self.members:
                    log.info("lock-step: %s joined", host)
                self.members.add(host)
                self.dropped.discard(host)
            else:
                if host in self.members:
                    log.warning("lock-step: %s left (its session ended); no longer waiting for it", host)
                self.members.discard(host)
            self._cond.notify_all()

    def _on_done(self, sample: zenoh.Sample) -> None:
        try:
            msg = messages.decode_sample(sample.payload.to_bytes(), str(sample.encoding), "lagr_msgs/msg/LockstepTick")
        except messages.DecodeError:
            self.malformed += 1
            return
        host = self.keys.host_from_done(str(sample.key_expr))
        with self._cond:
            # 0 is an answer for this tick only (a participant that names no later need).
            self._next[host] = int(msg.next) if msg.next else int(msg.tick) + 1
            if host in self.dropped:
                log.warning("lock-step: %s answers again; waiting for it from now on", host)
                self.dropped.discard(host)
            self._cond.notify_all()

    def wait_for_members(self, expected: set[str], stop: threading.Event, timeout_s: float) -> set[str]:
        """Block until every expected host joined; return the ones still missing."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not expected <= self.members and not stop.is_set() and time.monotonic() < deadline:
                self._cond.wait(0.1)
            return expected - self.members

    def active(self) -> set[str]:
        with self._cond:
            return self.members - self.dropped

    def wait_tick(self, tick_ns: int, stop: threading.Event) -> list[str]:
        """Block until every active member that needs ``tick_ns`` answered it; return hosts dropped meanwhile."""
        start = time.monotonic()
        warned = False
        newly_dropped: list[str] = []
        last: list[str] = []
        with self._cond:
            while not stop.is_set():
                missing = [h for h in self.members - self.dropped if self._next.get(h, -1) <= tick_ns]
                if not missing:
                    break
                last = missing
                waited = time.monotonic() - start
                if waited > self.drop_after_s:
                    for host in missing:
                        log.warning("lock-step: %s has not answered for %.1f s; dropping it", host, waited)
                        self.dropped.add(host)
                        newly_dropped.append(host)
                    continue
                if waited > self.warn_after_s and not warned:
                    log.warning("lock-step: waiting for %s (%.1f s without an answer)", ", ".join(sorted(missing)),
                                waited)
                    warned = True
                self._cond.wait(0.05)
        self.waited_s += time.monotonic() - start
        # The hosts answering last held the tick up: theirs is the wait.
        phase = (tick_ns // 10_000_000) % 10
        for host in last:
            share = (time.monotonic() - start) / len(last)
            self._waits.setdefault(host, []).append(share)
            self._phase_waits[host, phase] += share
        return newly_dropped

    def summary(self) -> str:
        """Where the wall time of waiting went, by host (for the log at the end of a run).

        Per host: the total, how many ticks it held up and the median hold, and the 10 ms phase of
        the 100 ms where most of it went (the planner's cycle runs at x.x1, the eyes poll at x.x0
        and x.x5): ``planner 3.7 s (885 waits, median 3.1 ms, 2.1 s at x.x1)``.
        """
        parts = []
        for host, waits in sorted(self._waits.items(), key=lambda item: -sum(item[1])):
            phase, at = max(((p, s) for (h, p), s in self._phase_waits.items() if h == host), key=lambda item: item[1])
            median = sorted(waits)[len(waits) // 2] * 1e3
            parts.append(f"{host} {sum(waits):.1f} s ({len(waits)} waits, median {median:.1f} ms, "
                         f"{at:.1f} s at x.x{phase})")
        return f"waited {self.waited_s:.1f} s wall for answers ({', '.join(parts) or 'none'})"

    def close(self) -> None:
        self._liveliness.undeclare()
        self._acks.undeclare()
