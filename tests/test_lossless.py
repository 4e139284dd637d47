"""In lock-step no sample is lost on the way to a slow host.

A host handles samples on the thread they arrive on (``in_arrival_order``), so
a slow handler holds up its link and the router's queue towards it fills.
Zenoh's default then drops what does not fit; in lock-step a lost clock tick,
CAN batch or patch changes the run, so there every publisher waits instead
(``SessionOptions.lossless``: the session's config says so for every
publisher on it). Free-running it still drops, so a stalled viewer cannot
hold up a robot's control loop.
"""

from __future__ import annotations

import argparse
import threading

import pytest
import zenoh

from lagr.hosting.host import Host
from lagr.hosting.session import SessionOptions, in_arrival_order, open_session, wait_for_subscribers
from lagr.vehicle.can_zenoh import ZenohBus
from lowlevel.bus import add_bus_arguments, open_bus

SAMPLES = 200
SIZE = 250_000  # 50 MB in all: more than the router's queue and both sockets' buffers hold (37 MB here)
STALL_S = 3.0


@pytest.fixture
def session(router):
    """``session(lossless)``: a client session as a host opens it, lock-step's (lossless) or not."""
    sessions = []

    def make(lossless: bool) -> zenoh.Session:
        sessions.append(open_session(SessionOptions(connect=[router], lossless=lossless)))
        return sessions[-1]

    yield make
    for s in sessions:
        s.close()


def _deliver(session, client, lossless: bool) -> set[int]:
    """Publish SAMPLES samples to a subscriber whose handler stalls on the first one until the
    publisher is done (or STALL_S has passed), as a busy host's handler holds up its link."""
    sender, receiver = session(lossless), client()
    got: set[int] = set()
    released, marker = threading.Event(), threading.Event()

    def handler(sample: zenoh.Sample) -> None:
        data = sample.payload.to_bytes()
        if data == b"end":
            marker.set()
            return
        got.add(int.from_bytes(data[:4], "big"))
        released.wait(STALL_S + 5)

    subscriber = receiver.declare_subscriber("test/lossless", in_arrival_order(handler))
    publisher = sender.declare_publisher("test/lossless")
    # sent after the data on the same link, and never dropped: when it comes, all that will come has
    end = sender.declare_publisher("test/lossless", congestion_control=zenoh.CongestionControl.BLOCK)
    try:
        assert wait_for_subscribers(publisher), "the subscription did not arrive"

        def publish() -> None:
            for i in range(SAMPLES):
                publisher.put(i.to_bytes(4, "big") + bytes(SIZE))

        sending = threading.Thread(target=publish, daemon=True)
        sending.start()
        sending.join(STALL_S)  # a lossless publisher waits here for the stalled subscriber
        released.set()
        sending.join(30)
        assert not sending.is_alive(), "the publisher never finished"
        end.put(b"end")
        assert marker.wait(30), "the end marker did not arrive"
    finally:
        released.set()
        for entity in (end, publisher, subscriber):
            entity.undeclare()
    return got


def test_a_lossless_sessions_publisher_reaches_a_slow_subscriber_with_every_sample(session, client):
    got = _deliver(session, client, lossless=True)
    assert got == set(range(SAMPLES)), f"{SAMPLES - len(got)} of {SAMPLES} samples lost"


def test_zenohs_default_drops_samples_a_slow_subscriber_cannot_take(session, client):
    # Why lock-step needs the other: the same traffic with drops allowed loses samples.
    got = _deliver(session, client, lossless=False)
    assert len(got) < SAMPLES


def test_a_lockstep_hosts_publishers_and_can_bus_wait_and_a_free_running_ones_drop(router):
    parser = argparse.ArgumentParser()
    add_bus_arguments(parser)
    for argv, expected in ((["--clock", "sim", "--lockstep"], zenoh.CongestionControl.BLOCK),
                           (["--clock", "sim"], zenoh.CongestionControl.DROP),
                           ([], zenoh.CongestionControl.DROP)):
        host = Host(Host.build_parser().parse_args([*argv, "--connect", router]))
        host.start()
        try:
            publisher = host.publisher("test/lossless/host", "std_msgs/msg/String")
            bus = open_bus(parser.parse_args([]), session=host.session, ns=host.keys.ns)
            try:
                assert isinstance(bus, ZenohBus)
                assert publisher._publisher.congestion_control == expected, argv
                assert bus._publisher.congestion_control == expected, argv
            finally:
                bus.shutdown()
        finally:
            host.close()
