"""Measuring a host's clock against the low-level host's: the estimate from four timestamps, an exchange
over real Zenoh sessions with one clock made wrong on purpose, and the states the bounds give."""

from __future__ import annotations

import logging
import time

import numpy as np
import pytest

from lagr.timing import time_sync
from lagr.timing.clock import ClockShift, WallClock
from lagr.wire.keys import Keys


def test_the_estimate_finds_the_offset_through_asymmetric_and_late_answers():
    rng = np.random.default_rng(4)
    true_offset = 0.030  # this host's clock minus the reference's
    estimator = time_sync.OffsetEstimator()
    for _ in range(16):
        out, back = rng.uniform(0.0003, 0.0008), rng.uniform(0.0003, 0.0008)
        if rng.random() < 0.3:
            back += rng.uniform(0.005, 0.05)  # an answer held up on the way back: its offset is skewed
        t0 = 1000.0 + rng.uniform(0, 10)  # on this host's clock
        t1 = t0 - true_offset + out  # on the reference's
        t2 = t1 + 0.0001
        t3 = t2 + true_offset + back
        estimator.add(t0, t1, t2, t3)
    estimate = estimator.estimate()
    assert abs(estimate.offset_s - true_offset) < 0.0005
    assert estimate.uncertainty_s >= abs(estimate.offset_s - true_offset) and estimate.uncertainty_s < 0.002
    assert estimate.exchanges == 16


def test_the_uncertainty_bounds_the_error_however_the_delays_split():
    rng = np.random.default_rng(11)
    for _ in range(300):
        true_offset = rng.uniform(-0.3, 0.3)
        estimator = time_sync.OffsetEstimator()
        for _ in range(int(rng.integers(1, 17))):
            out, back = rng.exponential(0.01), rng.exponential(0.01)  # a busy computer: long, lopsided delays
            t0 = 1000.0 + rng.uniform(0, 10)
            t1 = t0 - true_offset + out
            t2 = t1 + rng.uniform(0, 0.002)
            estimator.add(t0, t1, t2, t2 + true_offset + back)
            estimate = estimator.estimate()
            assert abs(estimate.offset_s - true_offset) <= estimate.uncertainty_s + 1e-12


def test_an_exchange_whose_clock_jumped_says_nothing():
    estimator = time_sync.OffsetEstimator()
    estimator.add(10.0, 10.0, 10.0, 9.0)  # answered before it was asked
    assert estimator.estimate() is None


def test_a_shifted_clock_is_measured_over_zenoh_against_the_reference(client):
    keys = Keys("timesync")
    reference, host = client(), client()
    served = time_sync.serve_reference(reference, keys.time_reference(), time.time)
    wrong = WallClock(ClockShift(0.2))
    monitor = time_sync.OffsetMonitor(host, keys.time_reference(), wrong.now)
    try:
        deadline = time.monotonic() + 10  # until the router knows the queryable: each try waits for its answer
        while not monitor.exchange():
            assert time.monotonic() < deadline, "the reference never answered"
        assert all(monitor.exchange() for _ in range(6))
        estimate = monitor.offset()
        assert abs(estimate.offset_s - 0.2) < 0.005 and estimate.uncertainty_s < 0.005
        agreement = time_sync.ClockAgreement(monitor, warn_ms=10, max_ms=50)
        assert agreement.state() == time_sync.OVER
        values = agreement.status_values()
        assert values["clock_offset"] == "over" and abs(values["clock_offset_ms"] - 200) < 5
    finally:
        served.undeclare()


class _SlowFirst:
    """The reference's clock, whose first reading is held up ``delay_s``: a busy computer slow to take the first
    request, which makes the first exchange's round trip long and its offset lopsided."""

    def __init__(self, delay_s: float) -> None:
        self.delay_s = delay_s

    def __call__(self) -> float:
        delay, self.delay_s = self.delay_s, 0.0
        if delay:
            time.sleep(delay)
        return time.time()


@pytest.mark.parametrize(("shift_s", "states"), [(0.0, {"settling", "ok"}), (0.030, {"settling", "warn"})])
def test_a_slow_first_answer_makes_no_false_warning_and_a_wrong_clock_is_still_found(client, caplog, shift_s,
                                                                                     states):
    keys = Keys(f"slowfirst{int(shift_s * 1e3)}")
    reference, host = client(), client()
    served = time_sync.serve_reference(reference, keys.time_reference(), _SlowFirst(0.0))
    monitor = time_sync.OffsetMonitor(host, keys.time_reference(), WallClock(ClockShift(shift_s)).now)
    agreement = time_sync.ClockAgreement(monitor, warn_ms=10, max_ms=50, logger=logging.getLogger("t"))
    caplog.set_level(logging.INFO, "t")
    try:
        deadline = time.monotonic() + 10  # until the router knows the queryable
        while not monitor.exchange():
            assert time.monotonic() < deadline, "the reference never answered"
        monitor.estimator.samples.clear()
        served.undeclare()
        served = time_sync.serve_reference(reference, keys.time_reference(), _SlowFirst(0.07))
        while not monitor.exchange():
            assert time.monotonic() < deadline, "the reference never answered"
        first = monitor.offset()
        assert first.uncertainty_s > 0.03, "the first exchange was the slow one"
        seen = [agreement.check()]
        for _ in range(4):
            assert monitor.exchange()
            seen.append(agreement.check())
    finally:
        served.undeclare()
    assert seen[0] == "settling" and set(seen) == states, seen
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == (1 if shift_s else 0), warnings
    assert abs(monitor.offset().offset_s - shift_s) < 0.005


def test_no_reference_is_unknown_not_wrong(client):
    monitor = time_sync.OffsetMonitor(client(), Keys("nobody").time_reference(), time.time)
    assert not monitor.exchange() and monitor.unanswered == 1 and monitor.offset() is None
    agreement = time_sync.ClockAgreement(monitor)
    assert agreement.state() == time_sync.UNKNOWN and "clock_offset_ms" not in agreement.status_values()


class _Fixed:
    """A monitor stand-in that reports what it is told (the bounds are what is tested here)."""

    def __init__(self) -> None:
        self.value: time_sync.Offset | None = None
        self.unanswered = 0

    def offset(self) -> time_sync.Offset | None:
        return self.value

    def stop(self) -> None:
        pass


def test_the_bounds_warn_once_per_worsening_and_say_when_the_clocks_agree_again(caplog):
    fixed = _Fixed()
    agreement = time_sync.ClockAgreement(fixed, warn_ms=10, max_ms=50, logger=logging.getLogger("t"))
    caplog.set_level(logging.INFO, "t")
    states = []
    for offset_ms in (5, 30, 31, 200, 210, 30, 4, 4):
        fixed.value = time_sync.Offset(offset_ms / 1e3, 0.0005, 16)
        states.append(agreement.check())
    assert states == ["ok", "warn", "warn", "over", "over", "warn", "ok", "ok"]
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 2 and "warning bound of 10 ms" in warnings[0] and "hard bound of 50 ms" in warnings[1]
    assert "+200.0 ms" in warnings[1] and "chrony" in warnings[1]
    assert [r.getMessage() for r in caplog.records if r.levelno == logging.INFO] == \
        ["this computer's clock agrees with the low-level host's again"]


@pytest.mark.parametrize(("offset_ms", "uncertainty_ms", "exchanges", "state"), [
    (38.6, 35.5, 1, "settling"),  # a correct clock's first exchange on a busy computer: neither within nor over
    (4.0, 5.0, 1, "ok"),  # within the warning bound, however the delays split
    (30.0, 1.0, 1, "warn"),  # over it by more than the uncertainty: found at the first exchange
    (253.0, 60.0, 1, "over"),  # a wide first estimate, but over the hard bound whatever it hides
    (60.0, 35.0, 1, "warn"),  # surely over the warning bound, perhaps not over the hard one
    (12.0, 2.0, 2, "warn"),  # narrow enough to be judged by itself
    (8.0, 6.0, 7, "settling"),
    (8.0, 6.0, 8, "ok"),  # enough exchanges: judged by itself
    (12.0, 6.0, 8, "warn"),
])
def test_the_bounds_are_judged_with_the_uncertainty(offset_ms, uncertainty_ms, exchanges, state):
    fixed = _Fixed()
    fixed.value = time_sync.Offset(offset_ms / 1e3, uncertainty_ms / 1e3, exchanges)
    agreement = time_sync.ClockAgreement(fixed, warn_ms=10, max_ms=50)
    assert agreement.state() == state
    assert agreement.status_values()["clock_offset_settled"] is (exchanges >= 8 or uncertainty_ms <= 2.5)


def test_a_settling_estimate_warns_of_nothing_and_a_settled_one_of_what_it_finds(caplog):
    fixed = _Fixed()
    agreement = time_sync.ClockAgreement(fixed, warn_ms=10, max_ms=50, logger=logging.getLogger("t"))
    caplog.set_level(logging.INFO, "t")
    states = []
    for offset_ms, uncertainty_ms, exchanges in ((38.6, 35.5, 1), (20.0, 15.0, 2), (0.4, 0.6, 3), (0.5, 0.5, 9)):
        fixed.value = time_sync.Offset(offset_ms / 1e3, uncertainty_ms / 1e3, exchanges)
        states.append(agreement.check())
    assert states == ["settling", "settling", "ok", "ok"]
    assert not caplog.records, "a correct clock is never reported off"


def test_a_clock_shift_ends_when_it_is_told_to():
    assert ClockShift(0.5).now_s() == 0.5
    assert ClockShift(0.5, ends_at=time.monotonic() + 60).now_s() == 0.5
    assert ClockShift(0.5, ends_at=time.monotonic() - 1).now_s() == 0.0
    assert WallClock(ClockShift(-3.0)).now() == pytest.approx(time.time() - 3.0, abs=0.01)


def test_after_a_clock_step_the_estimate_follows_within_a_few_exchanges():
    estimator = time_sync.OffsetEstimator()

    def exchange(offset: float, t: float) -> None:
        estimator.add(t, t - offset + 0.0004, t - offset + 0.0005, t + 0.0009)

    for i in range(16):
        exchange(0.2, 100.0 + i)
    assert abs(estimator.estimate().offset_s - 0.2) < 1e-3
    for i in range(3):
        exchange(0.0, 200.0 + i)  # the shift is gone: the clock stepped back
    assert abs(estimator.estimate().offset_s) < 1e-3 and estimator.estimate().exchanges == 3
    for i in range(2):
        exchange(0.2 + (0.02 if i else -0.02), 300.0 + i)  # two odd exchanges are not a step
    assert abs(estimator.estimate().offset_s) < 1e-3
