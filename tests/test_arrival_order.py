"""Samples one link brings reach a session's handlers in the order they were sent.

zenoh-python runs a plain-callable subscriber on a Python thread of its own,
so two keys' samples (a clock tick and the command sent after it) could be
handled out of order; every host subscribes through ``in_arrival_order`` and
its sim clock reads the tick a later sample was sent at.
"""

from __future__ import annotations

import threading

from lagr.hosting.session import in_arrival_order, wait_for_subscribers
from lagr.timing.clock import SimClock
from lagr.wire import messages
from lagr.wire.keys import Keys

KEYS = Keys()
N = 1500


class Arrivals:
    def __init__(self, expected: int) -> None:
        self.items: list = []
        self.expected = expected
        self._cond = threading.Condition()

    def add(self, item) -> None:
        with self._cond:
            self.items.append(item)
            self._cond.notify_all()

    def wait(self, timeout: float = 30.0) -> list:
        with self._cond:
            assert self._cond.wait_for(lambda: len(self.items) >= self.expected, timeout), (
                f"{len(self.items)} of {self.expected} samples arrived")
            return list(self.items)


def test_two_keys_samples_are_handled_in_the_order_they_were_sent(client):
    sender, receiver = client(), client()
    arrivals = Arrivals(N)
    subscribers = [receiver.declare_subscriber(f"test/order/{name}", in_arrival_order(
        lambda sample: arrivals.add(int(sample.payload.to_bytes())))) for name in ("a", "b")]
    publishers = [sender.declare_publisher(f"test/order/{name}") for name in ("a", "b")]
    try:
        assert all(wait_for_subscribers(p) for p in publishers), "the receiver's subscriptions did not arrive"
        for i in range(N):
            publishers[i % 2].put(str(i).encode())
        got = arrivals.wait()
    finally:
        for entity in subscribers + publishers:
            entity.undeclare()
    assert got == list(range(N))


def test_a_sample_sent_after_a_clock_tick_finds_the_clock_at_that_tick(client):
    sender, receiver = client(), client()
    clock = SimClock()
    clock.attach(receiver, KEYS.clock())
    seen = Arrivals(N)
    data = receiver.declare_subscriber("test/order/data", in_arrival_order(
        lambda sample: seen.add((int(sample.payload.to_bytes()), round(clock.now() * 100)))))
    pub_clock = sender.declare_publisher(KEYS.clock(), encoding=messages.encoding_for("rosgraph_msgs/msg/Clock"))
    pub_data = sender.declare_publisher("test/order/data")
    try:
        assert wait_for_subscribers(pub_clock) and wait_for_subscribers(pub_data), "no subscriptions arrived"
        for tick in range(1, N + 1):
            pub_clock.put(messages.encode(messages.default("rosgraph_msgs/msg/Clock",
                                                           clock=messages.time_msg(tick / 100))))
            pub_data.put(str(tick).encode())
        got = seen.wait()
    finally:
        for entity in (data, pub_clock, pub_data):
            entity.undeclare()
        clock.close()
    wrong = [(sent, clock_then) for sent, clock_then in got if sent != clock_then]
    assert not wrong, f"{len(wrong)} of {N} samples found the clock elsewhere, e.g. {wrong[:3]}"

