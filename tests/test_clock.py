"""The clock abstraction: sim time follows samples, rate loops run in that
time, and a backwards jump is reported instead of hanging a loop."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from itertools import pairwise

import pytest

from lagr.timing.clock import CLOCK_PERIOD_S, SimClock, WallClock
from lagr.wire import messages


def test_wall_clock_rate_loop_runs_at_rate():
    clock, stop = WallClock(), threading.Event()
    ticks = []
    first_slot = math.ceil(time.time() / 0.02 - 1e-6)
    for t in clock.every(50.0, stop):
        ticks.append(t)
        if len(ticks) == 11:
            break
    # Ticks keep to a fixed 20 ms schedule on whole multiples of the period: none comes
    # early (the i-th not before the i-th slot from the first), and a late one (a busy
    # machine) is made up by the next, so the average period stays 20 ms. (Counted by the
    # 20 ms window each tick fell in instead, a tick more than 20 ms late shared its window
    # with the next, on time.)
    assert all(t >= (first_slot + i) * 0.02 - 1e-6 for i, t in enumerate(ticks)), ticks
    assert all(b > a for a, b in pairwise(ticks)), ticks
    assert 0.18 <= ticks[-1] - ticks[0] <= 0.30, ticks


def test_wall_clock_wait_ends_at_its_time_and_a_stop_ends_it_early():
    clock, stop = WallClock(), threading.Event()
    target = time.time() + 0.03  # short enough to be slept through
    assert clock.wait_until(target, stop)
    assert time.time() >= target

    # a stop during a short wait: seen when the sleep ends, and the wait says it was stopped
    threading.Timer(0.01, stop.set).start()
    assert not clock.wait_until(time.time() + 0.04, stop)

    # a long wait watches the stop: it ends soon after, not at the target
    stop.clear()
    threading.Timer(0.05, stop.set).start()
    began = time.monotonic()
    assert not clock.wait_until(time.time() + 5.0, stop)
    assert time.monotonic() - began < 1.0


def test_sim_clock_waits_for_sim_time():
    clock, stop = SimClock(), threading.Event()
    assert not clock.started
    reached = threading.Event()

    def waiter():
        if clock.wait_until(10.0, stop):
            reached.set()

    thread = threading.Thread(target=waiter)
    thread.start()
    clock.feed(9.0)
    assert not reached.wait(0.2)
    clock.feed(10.0)
    assert reached.wait(2.0)
    thread.join(2.0)
    assert clock.now() == 10.0


def test_sim_rate_loop_ticks_in_sim_time():
    clock, stop = SimClock(), threading.Event()
    ticks: list[float] = []
    done = threading.Event()

    def loop():
        for t in clock.every(4.0, stop):
            ticks.append(t)
            if len(ticks) == 3:
                done.set()
                return

    thread = threading.Thread(target=loop)
    thread.start()
    t = 0.0
    while not done.is_set() and t < 5.0:
        clock.feed(t)
        t += 0.05
        done.wait(0.005)
    thread.join(2.0)
    assert ticks[1] - ticks[0] == pytest.approx(0.25, abs=0.051)
    assert ticks[2] - ticks[1] == pytest.approx(0.25, abs=0.051)


def test_backwards_jump_is_reported_and_wakes_loops():
    clock, stop = SimClock(), threading.Event()
    jumps = []
    clock.on_jump(lambda old, new: jumps.append((old, new)))
    clock.feed(100.0)
    result = []
    thread = threading.Thread(target=lambda: result.append(clock.wait_until(200.0, stop)))
    thread.start()
    clock.feed(5.0)
    thread.join(2.0)
    assert not thread.is_alive(), "a waiter must wake on a jump, not sleep until the old time"
    assert result == [False]
    assert jumps == [(100.0, 5.0)]
    assert clock.epoch == 1


def test_clock_ticks_that_never_came_are_counted_and_jumps_are_not():
    clock = SimClock()
    for tick in (1, 2, 3, 5, 6, 9):  # 4, 7 and 8 lost on the way
        clock.feed(round(tick * CLOCK_PERIOD_S, 9))
    assert clock.ticks_missed == 3
    clock.feed(30.0)  # a replay starting later on: a jump, not lost ticks
    clock.feed(30.01)
    clock.feed(2.0)  # and a restart
    clock.feed(2.01)
    assert clock.ticks_missed == 3
    assert clock.samples == 10


def test_rate_loop_restarts_after_a_jump():
    clock, stop = SimClock(), threading.Event()
    clock.feed(100.0)
    ticks: list[float] = []
    enough = threading.Event()

    def loop():
        for t in clock.every(10.0, stop):
            ticks.append(t)
            if t < 50.0 and len(ticks) >= 2:
                enough.set()
                return

    thread = threading.Thread(target=loop)
    thread.start()
    clock.feed(100.05)
    clock.feed(1.0)
    t = 1.0
    while not enough.wait(0.01) and t < 3.0:
        t += 0.05
        clock.feed(t)
    stop.set()
    thread.join(2.0)
    assert enough.is_set()
    assert ticks[-1] < 50.0


def test_stop_interrupts_a_sim_wait():
    clock, stop = SimClock(), threading.Event()
    thread = threading.Thread(target=lambda: clock.wait_until(1.0, stop))
    thread.start()
    stop.set()
    thread.join(1.0)
    assert not thread.is_alive()


def test_bad_rate_is_rejected():
    with pytest.raises(ValueError):
        next(WallClock().every(0, threading.Event()))
    with pytest.raises(ValueError):
        next(WallClock().every(10.0, threading.Event(), offset=0.1))


class _PlaysTheSimulator:
    """The simulator's side of lock-step against one in-process SimClock: tick every
    10 ms, and wait at each tick the host's last answer did not cover."""

    def __init__(self, clock: SimClock, loops: int = 0) -> None:
        self.clock = clock
        self.cond = threading.Condition()
        self.next_ns = -1
        self.waited_at: list[int] = []
        self.waiting_at: int | None = None
        self.tick_ns = 0
        self.answers: list[tuple[int, int, object]] = []  # (tick, next, what witness() said then)
        self.witness: Callable[[], object] = lambda: None
        clock.enable_lockstep(self._ack, loops=loops)

    def _ack(self, tick_ns: int, next_ns: int) -> None:
        with self.cond:
            assert next_ns > tick_ns, "an answer promises a later tick"
            self.answers.append((tick_ns, next_ns, self.witness()))
            self.next_ns = next_ns
            self.cond.notify_all()

    before_tick: Callable[[int], None] = staticmethod(lambda ns: None)  # what the simulator sends before a tick

    def run_to(self, end_s: float) -> None:
        while self.tick_ns < round(end_s * 1e9):
            self.tick_ns += 10_000_000
            ns = self.tick_ns
            self.before_tick(ns)
            self.clock.feed(messages.seconds(messages.time_msg(ns / 1e9)), ns)
            with self.cond:
                if self.next_ns <= ns:
                    self.waited_at.append(ns)
                    self.waiting_at = ns
                    self.cond.notify_all()
                    assert self.cond.wait_for(lambda ns=ns: self.next_ns > ns, timeout=10.0), f"no answer at {ns}"
                    self.waiting_at = None


def _loop_in_lockstep(clock: SimClock, stop: threading.Event, sim: _PlaysTheSimulator, loop: Callable[[], None],
                      end_s: float) -> None:
    """Run ``loop`` on a thread of its own while ``sim`` plays the simulator from 0 to ``end_s``; then stop it."""
    clock.feed(0.0, 0)
    thread = threading.Thread(target=loop)
    thread.start()
    try:
        with sim.cond:  # the loop's first answer: it has started, at 0 (where the clock holds until it has)
            assert sim.cond.wait_for(lambda: sim.answers, 10.0), "the loop never answered"
        sim.run_to(end_s)
    finally:
        stop.set()
        clock.close()
        thread.join(2.0)


def _stamp_loop(clock: SimClock, stop: threading.Event, ran: list[int], hz: float, inline: bool,
                offset: float = 0.0) -> Callable[[], None]:
    """A rate loop (``run_every`` if ``inline``, else ``every``) that notes each stamp (ns) it runs at in ``ran``."""

    def loop() -> None:
        if inline:
            clock.run_every(hz, lambda t: ran.append(round(t * 1e9)), stop, offset=offset)
            return
        for t in clock.every(hz, stop, offset=offset):
            ran.append(round(t * 1e9))

    return loop


def _ticks_a_10hz_loop_ran_at(offset: float = 0.0, inline: bool = False) -> tuple[list[int], _PlaysTheSimulator]:
    """Run a 10 Hz loop (``every``, or ``run_every`` if ``inline``) for 1 s of lock-step sim time; the
    stamps (ns) it ran at and the simulator."""
    clock, stop = SimClock(), threading.Event()
    sim = _PlaysTheSimulator(clock, loops=1)
    ran: list[int] = []
    sim.witness = lambda: tuple(ran)

    _loop_in_lockstep(clock, stop, sim, _stamp_loop(clock, stop, ran, 10.0, inline, offset), 1.0)
    return ran, sim


def test_lockstep_waits_only_at_the_ticks_a_loop_needs():
    ran, sim = _ticks_a_10hz_loop_ran_at()
    assert ran[0] == 0 and len(ran) >= 10
    # Waited at every tick the 10 Hz loop ran at (100 ms apart) after the one it began at, and at no other.
    assert sim.waited_at == ran[1:], (ran, sim.waited_at)


def test_an_offset_loop_runs_that_long_after_each_period_and_lockstep_waits_there():
    ran, sim = _ticks_a_10hz_loop_ran_at(offset=0.01)
    assert ran[:4] == [10_000_000, 110_000_000, 210_000_000, 310_000_000]
    assert set(ran) <= set(sim.waited_at), (ran, sim.waited_at)


@pytest.mark.parametrize("offset", [0.0, 0.01])
def test_run_every_keeps_every_s_schedule_and_answers_lockstep_once_each_tick_ran(offset):
    assert _ticks_a_10hz_loop_ran_at(offset, inline=True)[0][:9] == _ticks_a_10hz_loop_ran_at(offset)[0][:9]
    ran, sim = _ticks_a_10hz_loop_ran_at(offset, inline=True)
    assert len(ran) >= 9
    # The tick runs inside the clock sample's delivery, so the simulator never had to wait; but every
    # answer told it to wait at the loop's next slot, and the answer at each slot came after its tick.
    promised = {next_ns for _, next_ns, _ in sim.answers}
    assert set(ran[1:]) <= promised, (ran, sim.answers)
    for stamp in ran[1:]:
        answers_then = [seen for tick_ns, _, seen in sim.answers if tick_ns == stamp]
        assert answers_then and stamp in answers_then[0], f"answered {stamp} before its tick ran"


def _first_slot_of_a_loop_started_late(loops: int, inline: bool) -> tuple[list[int], list[tuple[int, int]]]:
    """A host whose 50 Hz loop (``run_every`` if ``inline``, else ``every``) starts only once the simulator
    has sent its first tick and got as far as it will without the loop (``loops``, as
    ``enable_lockstep`` has it); the stamps the loop ran at, and the answers before it started."""
    clock, stop = SimClock(), threading.Event()
    sim = _PlaysTheSimulator(clock, loops=loops)
    ran: list[int] = []
    playing = threading.Thread(target=sim.run_to, args=(0.3,))
    playing.start()
    if loops:  # held at its first tick, and still held a while on
        with sim.cond:
            assert sim.cond.wait_for(lambda: sim.waiting_at == 10_000_000, 10.0), "the simulator was not held"
            sim.cond.wait_for(lambda: sim.answers, 0.2)
    else:  # nothing holds it: through to the end
        playing.join(10.0)
    before = [(tick, next_ns) for tick, next_ns, _ in sim.answers]

    thread = threading.Thread(target=_stamp_loop(clock, stop, ran, 50.0, inline))
    thread.start()
    try:
        playing.join(10.0)
        assert not playing.is_alive(), "the simulator never got to its end"
    finally:
        stop.set()
        clock.close()
        thread.join(2.0)
    return ran, before


@pytest.mark.parametrize("inline", [False, True])
def test_a_host_holds_the_simulator_at_its_first_tick_until_its_loops_have_started(inline):
    ran, before = _first_slot_of_a_loop_started_late(loops=1, inline=inline)
    assert before == [], "no answer while the loop had yet to start"
    assert ran[:3] == [20_000_000, 40_000_000, 60_000_000], "the loop's first slot after the first tick, and on"
    # Told nothing of the loop to come, the clock answered every tick, and sim time ran on without it.
    ran, before = _first_slot_of_a_loop_started_late(loops=0, inline=inline)
    assert before[:2] == [(10_000_000, 10_000_001), (20_000_000, 20_000_001)], before[:2]
    assert ran == [] or ran[0] >= 300_000_000, ran


def _an_eye_polling(wake_if: bool) -> tuple[list[int], list[tuple[int, int]], list[int], int]:
    """A 20 Hz loop that looks for a "pair" the simulator sends before some ticks and works on each in a
    0.1 s budget, as the eye does, for 2 s of lock-step: the stamps it woke at, the lock-step answers,
    the stamps of the pairs it took up, and the slots that passed without waking it."""
    clock, stop = SimClock(), threading.Event()
    sim = _PlaysTheSimulator(clock, loops=1)
    pending: list[int] = []
    woke: list[int] = []
    taken: list[int] = []
    # a pair every 0.25 s, as the cameras send them (the first after 0.05 s)
    sim.before_tick = lambda ns: pending.append(ns) if ns % 250_000_000 == 50_000_000 else None

    def loop():
        for t in clock.every(20.0, stop, wake_if=(lambda: bool(pending)) if wake_if else None):
            woke.append(round(t * 1e9))
            if pending:
                taken.append(pending.pop())
                with clock.budget(0.1, stop):
                    pass

    _loop_in_lockstep(clock, stop, sim, loop, 2.0)
    return woke, [(tick, next_ns) for tick, next_ns, _ in sim.answers], taken, clock.polls_passed


def test_a_polling_loop_is_woken_only_when_there_is_something_to_do_and_lockstep_runs_the_same():
    woke, answers, taken, passed = _an_eye_polling(wake_if=True)
    woke_every_slot, answers_every_slot, taken_every_slot, passed_none = _an_eye_polling(wake_if=False)
    assert taken == taken_every_slot and len(taken) == 8, "the same pairs, taken up at the same ticks"
    assert answers == answers_every_slot, "the simulator heard the same answers at the same ticks"
    assert passed_none == 0 and len(woke_every_slot) >= 35, "without wake_if the loop woke at every slot"
    # With it, the loop woke at its first slot, at the slots with a pair and at each budget's end (where it
    # runs the slots the budget covered, as without), and at no other: the two slots before each next pair
    # passed without waking it.
    assert set(taken) <= set(woke) <= {0} | set(taken) | {p + 100_000_000 for p in taken}, woke
    assert set(woke_every_slot) - set(woke) == {p + d for p in taken for d in (150_000_000, 200_000_000)} - {0}
    assert passed == 2 * len(taken), passed


def test_a_polling_loop_whose_wake_if_fails_is_woken_and_the_failure_logged(caplog):
    clock, stop = SimClock(), threading.Event()
    woke = threading.Event()

    def broken() -> bool:
        raise RuntimeError("a bug in the test")

    def loop():
        for _ in clock.every(10.0, stop, wake_if=broken):
            woke.set()

    clock.feed(0.0, 0)
    thread = threading.Thread(target=loop)
    thread.start()
    try:
        for _ in range(1000):  # until the loop waits for its first slot
            if clock._polling:
                break
            threading.Event().wait(0.001)
        clock.feed(0.1, 100_000_000)
        assert woke.wait(5.0), "the loop ran at its slot"
    finally:
        stop.set()
        clock.close()
        thread.join(2.0)
    assert "wake_if failed" in caplog.text


def _run_every_in_thread(clock: SimClock, hz: float, tick) -> tuple[threading.Thread, threading.Event]:
    stop = threading.Event()
    thread = threading.Thread(target=clock.run_every, args=(hz, tick, stop))
    thread.start()
    return thread, stop


def _fed_until_registered(clock: SimClock, t: float) -> None:
    """Feed ``t`` until a run_every loop is registered (it registers once the clock has a time)."""
    for _ in range(1000):
        clock.feed(t)
        if clock._inline:
            return
        threading.Event().wait(0.001)
    raise AssertionError("run_every never registered its loop")


def test_run_every_ticks_on_the_thread_that_feeds_the_clock():
    clock = SimClock()
    ran: list[tuple[float, int]] = []
    thread, stop = _run_every_in_thread(clock, 50.0, lambda t: ran.append((t, threading.get_ident())))
    try:
        _fed_until_registered(clock, 0.0)
        for tick in range(1, 11):  # as the simulator's samples read: sec + nanosec * 1e-9
            ns = tick * 10_000_000
            clock.feed(messages.seconds(messages.time_msg(ns / 1e9)), ns)
    finally:
        stop.set()
        thread.join(2.0)
    assert not thread.is_alive(), "run_every returns once stopped"
    assert [round(t, 9) for t, _ in ran][-5:] == [0.02, 0.04, 0.06, 0.08, 0.1]
    # the first at 0.0, where the clock stood when the loop began, on the loop's own thread
    assert ran[0] == (0.0, thread.ident)
    assert {ident for _, ident in ran[1:]} == {threading.get_ident()}


def test_run_every_restarts_after_a_jump_and_goes_on_after_a_failing_tick(caplog):
    clock = SimClock()
    ran: list[float] = []

    def tick(t):
        ran.append(round(t, 9))
        if len(ran) == 1:
            raise RuntimeError("a bug in the first tick")

    thread, stop = _run_every_in_thread(clock, 10.0, tick)
    try:
        _fed_until_registered(clock, 100.0)
        clock.feed(100.1)
        clock.feed(1.0)  # a replay starting over
        clock.feed(1.05)
        clock.feed(1.1)
    finally:
        stop.set()
        thread.join(2.0)
    assert ran[-2:] == [1.0, 1.1], ran
    assert "a bug in the first tick" in caplog.text


def test_run_every_waits_for_a_running_tick_before_it_returns():
    clock = SimClock()
    started, release, finished = threading.Event(), threading.Event(), threading.Event()

    def tick(_t):
        started.set()
        release.wait(10.0)
        finished.set()

    thread, stop = _run_every_in_thread(clock, 10.0, tick)
    _fed_until_registered(clock, 0.05)
    feeder = threading.Thread(target=clock.feed, args=(0.1,))
    feeder.start()
    try:
        assert started.wait(5.0)
        stop.set()
        thread.join(0.2)
        assert thread.is_alive(), "returned while its tick was still running"
    finally:
        release.set()
        feeder.join(2.0)
        thread.join(2.0)
    assert finished.is_set() and not thread.is_alive()


def test_wall_clock_run_every_ticks_on_the_calling_thread():
    clock, stop = WallClock(), threading.Event()
    ran: list[int] = []

    def tick(_t):
        ran.append(threading.get_ident())
        if len(ran) == 3:
            stop.set()

    clock.run_every(100.0, tick, stop)
    assert ran == [threading.get_ident()] * 3


# (rate, first time to work at): 2.7 + 0.1 is 2.8000000000000003 in floats, which the tick at 2.8
# does not reach; the budget's end must still be that tick, not the next.
@pytest.mark.parametrize("hz, start", [(4.0, 0.2), (10.0, 2.65)])
def test_a_budget_lets_the_simulator_run_on_and_ends_at_its_time(hz, start):
    clock, stop = SimClock(), threading.Event()
    sim = _PlaysTheSimulator(clock, loops=1)
    started, release = threading.Event(), threading.Event()
    times: dict[str, float] = {}

    def loop():
        for t in clock.every(hz, stop):
            if t < start:
                continue
            times["took"] = t
            with clock.budget(0.1, stop):
                started.set()
                release.wait(10.0)  # the work: done when the test says
            times["published"] = clock.now()
            return

    clock.feed(0.0, 0)
    thread = threading.Thread(target=loop)
    thread.start()
    runner = threading.Thread(target=sim.run_to, args=(start + 0.8,))
    runner.start()
    try:
        assert started.wait(10.0)
        end_ns = round((times["took"] + 0.1) * 1e9)
        with sim.cond:
            # The work is still running, yet the simulator ticked on to the budget's end and waits there.
            assert sim.cond.wait_for(lambda: sim.waiting_at is not None and sim.waiting_at >= end_ns, timeout=10.0)
            assert sim.waiting_at == end_ns
        release.set()
        runner.join(10.0)
        assert not runner.is_alive()
    finally:
        release.set()
        stop.set()
        clock.close()
        thread.join(2.0)
    assert times["published"] == pytest.approx(times["took"] + 0.1, abs=1e-9)


def test_clock_samples_of_every_cdr_form_are_read_and_garbage_is_counted(client):
    from lagr.hosting.session import wait_for_subscribers
    from lagr.wire.keys import Keys

    sender, receiver = client(), client()
    clock = SimClock()
    clock.attach(receiver, Keys().clock())
    typename = "rosgraph_msgs/msg/Clock"
    publisher = sender.declare_publisher(Keys().clock())
    encoding = messages.encoding_for(typename)
    give_up = threading.Event()
    stop = threading.Timer(10.0, give_up.set)

    def cdr(t: float, little_endian: bool = True) -> bytes:
        msg = messages.default(typename, clock=messages.time_msg(t))
        return bytes(messages.typestore().serialize_cdr(msg, typename, little_endian=little_endian))

    sent = [
        (cdr(1.25), encoding),  # what the simulator sends: the one-unpack path
        (cdr(2.5, little_endian=False), encoding),  # the rest go through rosbags
        (cdr(3.75) + b"\0\0", encoding),  # padded
        (cdr(4.0), "application/cdr;std_msgs/msg/String"),  # the right bytes under another type: malformed
        (b"junk", encoding),
        (cdr(5.5), encoding),
    ]
    try:
        assert wait_for_subscribers(publisher)
        for payload, enc in sent:
            publisher.put(payload, encoding=enc)
        stop.start()
        assert clock.wait_until(5.5, give_up), "the last clock sample did not come"  # one link: in order
        assert clock.malformed == 2
        assert clock.samples == 4
        assert clock.epoch == 0  # 1.25, 2.5, 3.75, 5.5: a misread one would have been a jump
        assert clock.now() == 5.5
    finally:
        stop.cancel()
        publisher.undeclare()
        clock.close()
