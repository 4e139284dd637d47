"""The system clock: wall time on a real robot, the simulator's clock in sim.

Every host reads time only through a :class:`Clock`, so the same code runs on
wall time and on sim time (``<ns>/clock``, ``rosgraph_msgs/Clock``). Rates are
in this clock: ``for t in clock.every(4.0, stop): ...`` runs at 4 Hz of sim
time when simulated.

A sim clock that jumps backwards (a replay restarting) is not an error: the
clock bumps its ``epoch``, calls every registered jump callback with the old
and new time, and wakes every waiter so rate loops restart their schedule
instead of sleeping until the old time comes round again.

A host declares its periodic work as :class:`RateLoop` objects
(``Host.loops()``) and the host framework runs each with :meth:`Clock.run`:
what a loop asks for (an offset, polling with ``wake_if``, short work run
inline on the sim clock) is data in the loop, and how the clock keeps the
schedule and the lock-step answers stays in here. Underneath,
``clock.every(hz, stop)`` is the generator form and ``clock.run_every`` the
callback form, which on the sim clock runs on the thread that receives the
clock's samples.
"""

from __future__ import annotations

import logging
import math
import struct
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from lagr.hosting.session import in_arrival_order
from lagr.wire import messages

JumpCallback = Callable[[float, float], None]
log = logging.getLogger("lagr.timing.clock")

# The simulator publishes its clock every tick of its physics, 10 ms of sim time, in lock-step and
# free-running alike: a longer step between two samples is a sample lost on the way.
CLOCK_PERIOD_S = 0.01
_CLOCK_PERIOD_NS = round(CLOCK_PERIOD_S * 1e9)
# A step forward longer than this (1 s) is a jump (a replay starting later), not lost ticks.
_LOST_TICKS_MAX_NS = 1_000_000_000
# How often a waiter looks at its stop event even when no clock sample comes.
_POLL_S = 0.05
# Backwards steps smaller than this are jitter, not a jump.
_JUMP_TOLERANCE_S = 1e-6
# the longest wait on wall time that sleeps without watching ``stop``: what a stop may be late by
_SLEEP_AT_MOST_S = 0.05
_CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
_CLOCK_ENCODING = messages.encoding_for(_CLOCK_TYPE)
_CLOCK_CDR = struct.Struct("<4siI")  # CDR encapsulation, clock.sec, clock.nanosec


def _stamp_seconds(ns: int) -> float:
    """A clock stamp's time as ``messages.seconds`` reads it (sec + nanosec · 1e-9) — waiters compare these."""
    return ns // 1_000_000_000 + (ns % 1_000_000_000) * 1e-9


def _first_stamp_at_or_after(t: float) -> int:
    """The first clock stamp (ns) whose time, as a waiter compares it, is not before ``t``.

    Loop targets are sums of float periods (0.06000000000000001): the stamp the
    loop really wakes at is the one its float comparison lets through, and the
    simulator must wait for the host at exactly that tick.
    """
    ns = int(t * 1e9) - 1
    while _stamp_seconds(ns) < t:
        ns += 1
    return ns


def _first_slot(now: float, period: float, offset: float = 0.0) -> int:
    """The first slot (``offset`` + a whole multiple of ``period``) at or after ``now``, within float rounding."""
    return math.ceil((now - offset) / period - 1e-6)


def _on_stamp(t: float) -> float:
    """``t`` rounded to the clock stamp (whole ns) it stands for, as a waiter compares it.

    2.7 + 0.1 is 2.8000000000000003, which the tick at 2.8 does not reach: a time
    summed in floats must be put back on a stamp before anything waits for it.
    """
    return _stamp_seconds(round(t * 1e9))


def _slot_time(slot: int, period: float, offset: float = 0.0) -> float:
    """Slot ``slot``'s time on a clock stamp, so a loop wakes at exactly that tick."""
    return _on_stamp(slot * period + offset)


def _next_slot(slot: int, now: float, period: float, offset: float) -> int:
    """The slot after ``slot``, which ran at ``now``; a loop more than a period behind skips to the present."""
    slot += 1
    if now - _slot_time(slot, period, offset) > period:
        slot = _first_slot(now, period, offset) + 1
    return slot


def _period(hz: float, offset: float) -> float:
    """The period of a rate loop at ``hz``; ValueError for a rate or an offset that cannot be."""
    if hz <= 0:
        raise ValueError(f"rate must be positive, got {hz}")
    period = 1.0 / hz
    if not 0.0 <= offset < period:
        raise ValueError(f"offset must be in [0, {period:g}) s, got {offset}")
    return period


@dataclass(eq=False)
class _PollingLoop:
    """An :meth:`Clock.every` loop with ``wake_if``, waiting on the sim clock: the slot it waits for."""

    thread: int
    slot: int
    period: float
    offset: float
    wake_if: Callable[[], bool]

    def target(self) -> float:
        return _slot_time(self.slot, self.period, self.offset)


@dataclass(eq=False)
class _InlineLoop:
    """A :meth:`SimClock.run_every` loop: its schedule, and a lock held while its tick runs."""

    loop: int
    period: float
    offset: float
    tick: Callable[[float], None]
    slot: int = 0
    running: threading.Lock = field(default_factory=threading.Lock)

    def due(self, now: float) -> bool:
        return now >= _slot_time(self.slot, self.period, self.offset)


@dataclass(frozen=True)
class RateLoop:
    """Periodic work on a host's clock: ``tick(t)`` at ``hz``, on whole multiples of the period.

    ``offset`` shifts the schedule (0.01 s: x.01, x.11, … for a loop that should hear what
    the others sent at their ticks). ``wake_if``, for a loop that only polls, says whether a
    slot has work; where it says no, the slot passes without waking the loop (see
    :meth:`Clock.every`). ``short``: the tick is brief and waits for nothing, so on the sim
    clock it may run on the thread the clock's samples arrive on, before the lock-step
    answer, and wakes no thread of its own (the low-level host's drive frame and pose).
    """

    hz: float
    tick: Callable[[float], None]
    offset: float = 0.0
    wake_if: Callable[[], bool] | None = None
    short: bool = False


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

    def wait_started(self, stop: threading.Event, timeout_s: float | None = None) -> bool:
        """Block until the clock has a time (immediate for wall time)."""
        return True

    # Lock-step bookkeeping: a rate loop is "idle" while it waits for a time
    # still ahead; a participant acks a tick once all its loops are idle, and
    # says in the ack the earliest time any of them needs, so the simulator
    # does not wait for it at the ticks in between.
    def _loop_register(self) -> int:
        return 0

    @contextmanager
    def budget(self, seconds: float, stop: threading.Event) -> Iterator[None]:
        """Do a rate loop's work in ``seconds`` of this clock, and finish at that time.

        In lock-step the simulator keeps ticking while the work runs, up to
        ``seconds`` after now, and waits there if it is not done; the block
        then returns at exactly that time, so whatever the loop publishes
        after it has the same delay in sim time however loaded the machine
        is (unless the work overran it, free-running). On wall time it is no
        more than the work itself.
        """
        yield

    def _loop_waiting(self, loop: int, target: float) -> None:
        pass

    def _loop_busy(self, loop: int) -> None:
        pass

    def _loop_unregister(self, loop: int) -> None:
        pass

    def every(self, hz: float, stop: threading.Event, offset: float = 0.0,
              wake_if: Callable[[], bool] | None = None) -> Iterator[float]:
        """Yield the time at ``hz`` in this clock until ``stop`` is set.

        The schedule falls on whole multiples of the period (a 10 Hz loop runs
        at x.0, x.1, ...), so loops of different hosts at related rates run
        at the same ticks, and in lock-step the simulator waits for them
        together; ``offset`` shifts it (0.01: x.01, x.11, ...), for a loop
        that should hear what the others sent at their ticks. A loop that
        falls behind skips the missed ticks rather than running them back to
        back; a backwards jump restarts the schedule from the new time.

        ``wake_if``, for a loop that only polls (an eye looking for a new
        pair), says whether there is anything to do at a slot. On the sim
        clock it is asked as the slot's sample arrives, on the thread that
        feeds the clock and under the clock's lock, so it may only read state
        (no locks, no calls into the clock); when it says no, the slot passes
        without waking the loop's thread, and in lock-step the answer leaves
        at once — what the loop would have done, a thread hop sooner. Other
        clocks wake the loop at every slot.
        """
        period = _period(hz, offset)
        if not self.wait_started(stop):
            return
        loop = self._loop_register()
        try:
            slot = _first_slot(self.now(), period, offset)
            while not stop.is_set():
                epoch = self.epoch
                reached, slot = self._wait_slot(loop, slot, period, offset, stop, wake_if)
                self._loop_busy(loop)
                if not reached or self.epoch != epoch:
                    if stop.is_set():
                        return
                    slot = _first_slot(self.now(), period, offset)  # jumped back: start over from the new time
                    continue
                now = self.now()
                yield now
                slot = _next_slot(slot, now, period, offset)
        finally:
            self._loop_unregister(loop)

    def _wait_slot(self, loop: int, slot: int, period: float, offset: float, stop: threading.Event,
                   wake_if: Callable[[], bool] | None) -> tuple[bool, int]:
        """Wait for ``slot`` (as :meth:`wait_until`); the slot reached, which a clock may have moved on."""
        next_t = _slot_time(slot, period, offset)
        self._loop_waiting(loop, next_t)
        return self.wait_until(next_t, stop), slot

    def run_every(self, hz: float, tick: Callable[[float], None], stop: threading.Event,
                  offset: float = 0.0) -> None:
        """Call ``tick(t)`` on :meth:`every`'s schedule until ``stop`` is set, then return.

        Here the calling thread runs it; :class:`SimClock` runs it on the
        thread its samples arrive on (see there).
        """
        for now in self.every(hz, stop, offset):
            tick(now)

    def run(self, loop: RateLoop, stop: threading.Event) -> None:
        """Run ``loop`` until ``stop`` is set, then return."""
        if loop.short:
            self.run_every(loop.hz, loop.tick, stop, offset=loop.offset)
            return
        for now in self.every(loop.hz, stop, offset=loop.offset, wake_if=loop.wake_if):
            loop.tick(now)

    def close(self) -> None:
        pass


@dataclass(frozen=True)
class ClockShift:
    """A system clock made wrong on purpose, for tests and debugging (``--clock-shift-ms``): ``shift_s``
    ahead (behind if negative) until ``ends_at`` (``time.monotonic``), for ever when None."""

    shift_s: float
    ends_at: float | None = None

    def now_s(self) -> float:
        return self.shift_s if self.ends_at is None or time.monotonic() < self.ends_at else 0.0


class WallClock(Clock):
    """System time (``time.time``), as stamps on a real robot use; ``shift`` makes it wrong on purpose."""

    def __init__(self, shift: ClockShift | None = None) -> None:
        super().__init__()
        self.shift = shift

    def now(self) -> float:
        return time.time() + (self.shift.now_s() if self.shift is not None else 0.0)

    def wait_until(self, t: float, stop: threading.Event) -> bool:
        while True:
            remaining = t - self.now()
            if remaining <= 0:
                return True
            if remaining <= _SLEEP_AT_MOST_S:
                # A plain sleep, not stop.wait: a rate loop waits like this at every slot, and
                # waiting on the Event makes and queues a waiter lock every time, which costs an
                # empty 50 Hz loop about 40 % more CPU than sleeping (docs/lowlevel.md, Performance notes).
                # A stop is then seen at the slot, at most _SLEEP_AT_MOST_S late.
                time.sleep(remaining)
                if stop.is_set():
                    return False
            elif stop.wait(min(remaining - _SLEEP_AT_MOST_S, 0.5)):
                return False


class SimClock(Clock):
    """Follows ``rosgraph_msgs/Clock`` samples on ``<ns>/clock``.

    ``feed`` takes one decoded time; :meth:`attach` subscribes a Zenoh
    session. Malformed clock samples are counted in ``malformed`` and ignored;
    ticks that never came (a step of more than one ``CLOCK_PERIOD_S`` between
    two samples, up to a second) are counted in ``ticks_missed``: Zenoh dropped
    them on the way, and with them perhaps other samples of that link.
    """

    def __init__(self) -> None:
        super().__init__()
        self._cond = threading.Condition()
        self._time: float | None = None
        self.malformed = 0
        self.samples = 0
        self.ticks_missed = 0
        self._subscriber = None
        self._time_ns = 0
        self._targets: dict[int, float] = {}  # waiting thread -> the time it waits for
        self._loops: dict[int, float | None] = {}  # loop -> the time it waits for (None: busy)
        self._holds: dict[int, float] = {}  # busy loop -> the end of its budget
        self._thread_loops: dict[int, int] = {}  # thread -> its rate loop
        self._inline: tuple[_InlineLoop, ...] = ()  # run_every's loops, run by feed
        self._polling: dict[int, _PollingLoop] = {}  # loop -> the every(wake_if=...) loop now waiting
        self.polls_passed = 0  # slots that passed without waking their loop (wake_if said no)
        self._next_loop = 1
        self._loops_awaited = 0  # rate loops the host will start that have not yet (enable_lockstep)
        self._ack: Callable[[int, int], None] | None = None
        self._ack_lock = threading.Lock()  # one answer at a time, in the order they were decided
        self._acked_next: int | None = None  # the "next" of the last answer
        self._closed = False

    def attach(self, session, key: str) -> None:
        messages.prepare(_CLOCK_TYPE)
        self._subscriber = session.declare_subscriber(key, in_arrival_order(self._on_sample))

    def _on_sample(self, sample) -> None:
        payload = sample.payload.to_bytes()
        # Every host hears 100 of these a second. The simulator's are 12 bytes of little-endian
        # CDR, read here in one unpack; anything else (padded, big-endian, garbage) by rosbags.
        if (len(payload) == _CLOCK_CDR.size and payload[:4] == messages.CDR_LE_HEADER
                and str(sample.encoding) == _CLOCK_ENCODING):
            _, sec, nanosec = _CLOCK_CDR.unpack(payload)
        else:
            try:
                clock = messages.decode_sample(payload, str(sample.encoding), _CLOCK_TYPE).clock
            except messages.DecodeError:
                self.malformed += 1
                return
            sec, nanosec = clock.sec, clock.nanosec
        self.feed(sec + nanosec * 1e-9, sec * 1_000_000_000 + nanosec)

    def feed(self, t: float, stamp_ns: int | None = None) -> None:
        jumped_from = None
        with self._cond:
            self.samples += 1
            previous_ns = self._time_ns
            self._time_ns = int(round(t * 1e9)) if stamp_ns is None else stamp_ns
            step_ns = self._time_ns - previous_ns
            if self._time is not None and 0 < step_ns <= _LOST_TICKS_MAX_NS:
                self.ticks_missed += max(0, round(step_ns / _CLOCK_PERIOD_NS) - 1)
            if self._time is not None and t < self._time - _JUMP_TOLERANCE_S:
                jumped_from = self._time
                self.epoch += 1
            self._time = t
            if jumped_from is None:
                self._pass_idle_polls(t)
            # Wake waiters only when one of them is due (or time jumped): a 100 Hz clock
            # would otherwise wake a 10 Hz loop ten times for each tick it runs.
            if jumped_from is not None or not self._targets or t >= min(self._targets.values()):
                self._cond.notify_all()
            answer_due = self._ack is not None and (self._acked_next is None or self._time_ns >= self._acked_next)
        if jumped_from is not None:
            self._report_jump(jumped_from, t)
        for inline in self._inline:
            if jumped_from is not None:  # the schedule starts over from the new time, as every()'s does
                inline.slot = _first_slot(t, inline.period, inline.offset)
            if inline.due(t):
                self._run_inline(inline, t)
                answer_due = self._ack is not None
        if answer_due:
            self._answer()

    def _pass_idle_polls(self, t: float) -> None:
        """Move every polling loop due at ``t`` whose ``wake_if`` says no on to its next slot (under the lock)."""
        for loop, poll in self._polling.items():
            target = poll.target()
            if t < target or self._loops.get(loop) != target:
                continue
            try:
                wake = poll.wake_if()
            except Exception:  # a broken test wakes the loop, which then does what it always did
                log.exception("a polling loop's wake_if failed at %.3f s", t)
                wake = True
            if not wake:
                poll.slot = _next_slot(poll.slot, t, poll.period, poll.offset)
                self._loops[loop] = self._targets[poll.thread] = poll.target()
                self.polls_passed += 1

    def _wait_slot(self, loop: int, slot: int, period: float, offset: float, stop: threading.Event,
                   wake_if: Callable[[], bool] | None) -> tuple[bool, int]:
        if wake_if is None:
            return super()._wait_slot(loop, slot, period, offset, stop, wake_if)
        me = threading.get_ident()
        poll = _PollingLoop(me, slot, period, offset, wake_if)
        with self._cond:
            epoch = self.epoch
            self._polling[loop] = poll
            self._loops[loop] = self._targets[me] = poll.target()
        self._answer()
        with self._cond:
            try:  # the target moves on while wake_if says no
                return self._wait_locked(poll.target, epoch, stop), poll.slot
            finally:  # under the same hold as the wait's end: no sample can pass a slot the loop now runs
                self._polling.pop(loop, None)
                self._targets.pop(me, None)

    def run_every(self, hz: float, tick: Callable[[float], None], stop: threading.Event,
                  offset: float = 0.0) -> None:
        """Call ``tick(t)`` on :meth:`every`'s schedule until ``stop`` is set, then return.

        The tick runs on the thread that feeds the clock (Zenoh's, for an
        attached clock) as the sample that reaches its slot arrives, before the
        lock-step answer for that tick; the calling thread only waits for
        ``stop``. A loop so run wakes no thread of its own and its answer
        hops no thread. It holds up the clock's later samples while it runs,
        so it must be short, and must not wait for anything the clock's link
        would bring; a tick that raises is logged, and the loop goes on.
        """
        period = _period(hz, offset)
        if not self.wait_started(stop):
            return
        inline = _InlineLoop(self._loop_register(), period, offset, tick)
        now = self.now()
        inline.slot = _first_slot(now, period, offset)
        if inline.due(now):  # the clock stands on a slot: its tick is now, on this thread, as every()'s
            self._run_inline(inline, now)
        with self._cond:
            self._loops[inline.loop] = _slot_time(inline.slot, period, offset)
            self._inline = (*self._inline, inline)
        self._answer()
        try:
            stop.wait()
        finally:
            with self._cond:
                self._inline = tuple(loop for loop in self._inline if loop is not inline)
            with inline.running:  # a tick under way finishes before its owner tears down
                self._loop_unregister(inline.loop)

    def _run_inline(self, inline: _InlineLoop, now: float) -> None:
        with inline.running:
            with self._cond:
                self._loops[inline.loop] = None  # busy: no lock-step answer until the tick is done
            try:
                inline.tick(now)
            except Exception:  # a bug in one tick must not stop the clock
                log.exception("a %g Hz tick failed at %.3f s", 1.0 / inline.period, now)
            inline.slot = _next_slot(inline.slot, now, inline.period, inline.offset)
            with self._cond:
                if inline.loop in self._loops:
                    self._loops[inline.loop] = _slot_time(inline.slot, inline.period, inline.offset)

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
                return self._wait_locked(lambda: t, epoch, stop)
            finally:
                self._targets.pop(me, None)

    def _wait_locked(self, target: Callable[[], float], epoch: int, stop: threading.Event) -> bool:
        """Wait (holding ``_cond``) until the time reaches ``target()``, read afresh at every wake-up."""
        while self._time is None or self._time < target():
            if stop.is_set() or self.epoch != epoch or self._closed:
                return False
            self._cond.wait(_POLL_S)
        return self.epoch == epoch

    # --- lock-step participation ------------------------------------------------

    def enable_lockstep(self, ack: Callable[[int, int], None], loops: int = 0) -> None:
        """Call ``ack(tick_ns, next_ns)`` when every rate loop is idle at a tick the simulator waits for.

        ``next_ns`` is the earliest sim time any loop needs (its next wake-up or
        the end of a running budget): the simulator need not wait for this
        host again before it.

        ``loops`` is how many rate loops the host will start: until that many
        have, no answer leaves, so the simulator waits at its first tick and
        every loop begins at the same sim time however late its thread came
        up. (Answered at once, sim time ran on while a loaded host's threads
        started, and its loops began a tick or ten later from run to run.)
        """
        with self._cond:
            self._loops_awaited = loops
        self._ack = ack
        self._answer()

    def _loop_register(self) -> int:
        with self._cond:
            loop = self._next_loop
            self._next_loop += 1
            self._loops_awaited = max(0, self._loops_awaited - 1)
            self._loops[loop] = None
            self._thread_loops[threading.get_ident()] = loop
            return loop

    def _loop_waiting(self, loop: int, target: float) -> None:
        with self._cond:
            self._loops[loop] = target
        self._answer()

    def _loop_busy(self, loop: int) -> None:
        with self._cond:
            self._loops[loop] = None

    def _loop_unregister(self, loop: int) -> None:
        with self._cond:
            self._loops.pop(loop, None)
            self._holds.pop(loop, None)
            self._thread_loops.pop(threading.get_ident(), None)
        self._answer()

    @contextmanager
    def budget(self, seconds: float, stop: threading.Event) -> Iterator[None]:
        # Off a stamp, the work came out a tick late (2.81 for 2.8), where the planner's cycle runs.
        end = _on_stamp(self.now() + seconds)
        loop = self._thread_loops.get(threading.get_ident())
        if loop is not None:
            with self._cond:
                self._holds[loop] = end
            self._answer()  # the simulator may tick on now, up to the budget's end
        try:
            yield
        finally:
            if loop is not None:
                # Still held while waiting: the simulator may tick up to the end, not past it.
                self.wait_until(end, stop)
                with self._cond:
                    self._holds.pop(loop, None)

    def _next_need_ns(self) -> int | None:
        """The earliest sim time (ns) a loop needs, or None while one is busy without a budget ahead."""
        if self._loops_awaited:
            return None  # a rate loop has yet to start: hold the simulator where it is
        now = self._time
        earliest = None
        for loop, target in self._loops.items():
            if target is None:
                target = self._holds.get(loop)
            if target is None or target <= now:
                return None
            earliest = target if earliest is None else min(earliest, target)
        # No rate loop running (a host without any, or one whose loops have ended): every tick.
        return self._time_ns + 1 if earliest is None else _first_stamp_at_or_after(earliest)

    def _answer(self) -> None:
        """Send the lock-step answer if one is owed now.

        Called by whichever thread changed what is owed (a clock sample, a loop
        going idle, a budget starting), so an answer leaves as soon as it can,
        without a thread hop.
        """
        if self._ack is None:
            return
        with self._ack_lock:
            with self._cond:
                if self._closed or self._time is None:
                    return
                need = self._next_need_ns()
                acked = self._acked_next
                # Owed when time reached what the last answer promised, or when a loop now
                # needs an earlier time than that (one just started).
                if need is None or not (acked is None or self._time_ns >= acked or need < acked):
                    return
                tick = self._time_ns
                self._acked_next = need
            try:
                self._ack(tick, need)
            except Exception:  # a closing session must not break the thread that answered
                pass

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        with self._ack_lock:
            pass  # an answer already being sent finishes before the caller undeclares its publisher
        if self._subscriber is not None:
            self._subscriber.undeclare()
            self._subscriber = None
