"""The clock abstraction: sim time follows samples, rate loops run in that
time, and a backwards jump is reported instead of hanging a loop."""

from __future__ import annotations

import threading

import pytest

from lagr.clock import SimClock, WallClock


def test_wall_clock_rate_loop_runs_at_rate():
    clock, stop = WallClock(), threading.Event()
    ticks = []
    for t in clock.every(50.0, stop):
        ticks.append(t)
        if len(ticks) == 11:
            break
    # Ticks keep to a fixed 20 ms schedule: none comes early, and a late one (a busy
    # machine) is made up by the next, so the average period stays 20 ms.
    assert all(t - ticks[0] >= i * 0.02 - 0.002 for i, t in enumerate(ticks)), ticks
    assert 0.18 <= ticks[-1] - ticks[0] <= 0.30, ticks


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
