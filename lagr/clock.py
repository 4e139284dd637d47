"""The system clock: wall time on a real robot, the simulator's clock in sim.

Every host reads time only through a :class:`Clock`, so the same code runs on
wall time and on sim time (``<ns>/clock``, ``rosgraph_msgs/Clock``). Rates are
in this clock: ``for t in clock.every(4.0, stop): ...`` runs at 4 Hz of sim
time when simulated.

A sim clock that jumps backwards (a replay restarting) is not an error: the
clock bumps its ``epoch``, calls every registered jump callback with the old
and new time, and wakes every waiter so rate loops restart their schedule
instead of sleeping until the old time comes round again.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

from lagr import messages

JumpCallback = Callable[[float, float], None]

# How often a waiter looks at its stop event even when no clock sample comes.
_POLL_S = 0.05
# Backwards steps smaller than this are jitter, not a jump.
_JUMP_TOLERANCE_S = 1e-6


class Clock:
    """Time source shared by one host's threads."""

    def __init__(self) -> None:
        self._jump_callbacks: list[JumpCallback] = []
        self.epoch = 0  # bumped on every backwards jump

    def now(self) -> float:
        raise NotImplementedError

    def on_jump(self, callback: JumpCallback) -> None:
        self._jump_callbacks.append(callback)

    def _report_jump(self, old: float, new: float) -> None:
        for callback in list(self._jump_callbacks):
            callback(old, new)

    def wait_until(self, t: float, stop: threading.Event) -> bool:
        """Block until time ``t``; False if stopped or the clock jumped back."""
        raise NotImplementedError

    def sleep(self, duration: float, stop: threading.Event) -> bool:
        return self.wait_until(self.now() + duration, stop)

    def wait_started(self, stop: threading.Event, timeout_s: float | None = None) -> bool:
        """Block until the clock has a time (immediate for wall time)."""
        return True

    # Lock-step bookkeeping: a rate loop is "idle" while it waits for a time
    # still ahead; a participant acks a tick once all its loops are idle.
    def _loop_register(self) -> int:
        return 0

    def _loop_waiting(self, loop: int, target: float) -> None:
        pass

    def _loop_busy(self, loop: int) -> None:
        pass

    def _loop_unregister(self, loop: int) -> None:
        pass

    def every(self, hz: float, stop: threading.Event) -> Iterator[float]:
        """Yield the time at ``hz`` in this clock until ``stop`` is set.

        A loop that falls behind skips the missed ticks rather than running
        them back to back; a backwards jump restarts the schedule from now.
        """
        if hz <= 0:
            raise ValueError(f"rate must be positive, got {hz}")
        period = 1.0 / hz
        if not self.wait_started(stop):
            return
        loop = self._loop_register()
        try:
            next_t = self.now()
            while not stop.is_set():
                epoch = self.epoch
                self._loop_waiting(loop, next_t)
                reached = self.wait_until(next_t, stop)
                self._loop_busy(loop)
                if not reached or self.epoch != epoch:
                    if stop.is_set():
                        return
                    next_t = self.now()  # jumped back: start over from the new time
                    continue
                now = self.now()
                yield now
                next_t += period
                if now - next_t > period:
                    next_t = now + period
        finally:
            self._loop_unregister(loop)

    def close(self) -> None:
        pass


class WallClock(Clock):
    """System time (``time.time``), as stamps on a real robot use."""

    def now(self) -> float:
        return time.time()

    def wait_until(self, t: float, stop: threading.Event) -> bool:
        while True:
            remaining = t - time.time()
            if remaining <= 0:
                return True
            if stop.wait(min(remaining, 0.5)):
                return False


class SimClock(Clock):
    """Follows ``rosgraph_msgs/Clock`` samples on ``<ns>/clock``.

    ``feed`` takes one decoded time; :meth:`attach` subscribes a Zenoh
    session. Malformed clock samples are counted in ``malformed`` and ignored.
    """

    def __init__(self) -> None:
        super().__init__()
        self._cond = threading.Condition()
        self._time: float | None = None
        self.malformed = 0
        self.samples = 0
        self._subscriber = None
        self._time_ns = 0
        self._targets: dict[int, float] = {}  # waiting thread -> the time it waits for
        self._loops: dict[int, float | None] = {}
        self._next_loop = 1
        self._ack: Callable[[int], None] | None = None
        self._ack_thread: threading.Thread | None = None
        self._closed = False
        self.acks = 0

    def attach(self, session, key: str) -> None:
        self._subscriber = session.declare_subscriber(key, self._on_sample)

    def _on_sample(self, sample) -> None:
        try:
            msg = messages.decode_sample(
                sample.payload.to_bytes(), str(sample.encoding), "rosgraph_msgs/msg/Clock"
            )
        except messages.DecodeError:
            self.malformed += 1
            return
        self.feed(messages.seconds(msg.clock), msg.clock.sec * 1_000_000_000 + msg.clock.nanosec)

    def feed(self, t: float, stamp_ns: int | None = None) -> None:
        jumped_from = None
        with self._cond:
            self.samples += 1
            self._time_ns = int(round(t * 1e9)) if stamp_ns is None else stamp_ns
            if self._time is not None and t < self._time - _JUMP_TOLERANCE_S:
                jumped_from = self._time
                self.epoch += 1
            self._time = t
            # Wake waiters only when one of them is due (or time jumped, or a lock-step
            # ack may be owed): a 100 Hz clock would otherwise wake a 10 Hz loop ten
            # times for each tick it runs.
            if self._ack is not None or jumped_from is not None or not self._targets or \
                    t >= min(self._targets.values()):
                self._cond.notify_all()
        if jumped_from is not None:
            self._report_jump(jumped_from, t)

    @property
    def started(self) -> bool:
        return self._time is not None

    def now(self) -> float:
        return self._time if self._time is not None else 0.0

    def wait_started(self, stop: threading.Event, timeout_s: float | None = None) -> bool:
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        with self._cond:
            while self._time is None:
                if stop.is_set() or (deadline is not None and time.monotonic() > deadline):
                    return False
                self._cond.wait(_POLL_S)
        return True

    def wait_until(self, t: float, stop: threading.Event) -> bool:
        me = threading.get_ident()
        with self._cond:
            epoch = self.epoch
            self._targets[me] = t
            try:
                while self._time is None or self._time < t:
                    if stop.is_set() or self.epoch != epoch:
                        return False
                    self._cond.wait(_POLL_S)
                return self.epoch == epoch
            finally:
                self._targets.pop(me, None)

    # --- lock-step participation ------------------------------------------------

    def enable_lockstep(self, ack: Callable[[int], None]) -> None:
        """Call ``ack(tick_ns)`` once per clock tick, when every rate loop is idle."""
        self._ack = ack
        self._ack_thread = threading.Thread(target=self._ack_loop, name="lockstep-ack", daemon=True)
        self._ack_thread.start()

    def _loop_register(self) -> int:
        with self._cond:
            loop = self._next_loop
            self._next_loop += 1
            self._loops[loop] = None
            return loop

    def _loop_waiting(self, loop: int, target: float) -> None:
        with self._cond:
            self._loops[loop] = target
            self._cond.notify_all()

    def _loop_busy(self, loop: int) -> None:
        with self._cond:
            self._loops[loop] = None

    def _loop_unregister(self, loop: int) -> None:
        with self._cond:
            self._loops.pop(loop, None)
            self._cond.notify_all()

    def _idle(self) -> bool:
        now = self._time
        return all(target is not None and target > now for target in self._loops.values())

    def _ack_loop(self) -> None:
        acked: int | None = None
        while True:
            with self._cond:
                while not self._closed and (self._time is None or self._time_ns == acked or not self._idle()):
                    self._cond.wait(_POLL_S)
                if self._closed:
                    return
                tick = self._time_ns
            try:
                self._ack(tick)
                self.acks += 1
            except Exception:  # a closing session must not kill the thread noisily
                pass
            acked = tick

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        if self._ack_thread is not None:
            self._ack_thread.join(timeout=1.0)
        if self._subscriber is not None:
            self._subscriber.undeclare()
            self._subscriber = None
