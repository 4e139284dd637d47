"""Zenoh figures: one-way latency from a publisher to a subscriber in another
process, through a ``lagr router`` on loopback.

Both processes stamp with ``time.monotonic_ns`` (CLOCK_MONOTONIC is one clock
for every process on a Linux machine), so the subscriber measures one-way
latency directly. Messages are paced (1 kHz small, 20 Hz stereo pairs) so
the figure is latency, not queueing under a throughput flood.

Run as ``python -m bench.zenoh_latency --sub ENDPOINT`` it is the subscriber.
"""

from __future__ import annotations

import argparse
import json
import struct
import sys
import threading
import time

import zenoh

from bench.figures import Figure, percentile
from deploy.processes import Child, python_module, router_process
from lagr.hosting.session import open_client, wait_for_subscribers
from lagr.wire.keys import Keys

KEYS = Keys("lagrbench")
STAMP = struct.Struct("<qI")  # send time (ns), sequence


def _subscriber(endpoint: str) -> int:
    session = open_client(endpoint)
    latencies: dict[str, list[float]] = {"small": [], "stereo": []}
    done = threading.Event()

    def on_data(kind: str):
        def handler(sample: zenoh.Sample) -> None:
            now = time.monotonic_ns()
            sent, _ = STAMP.unpack_from(sample.payload.to_bytes())
            latencies[kind].append((now - sent) / 1e6)
        return handler

    subs = [
        session.declare_subscriber(KEYS.bench("small"), on_data("small")),
        session.declare_subscriber(KEYS.bench("stereo"), on_data("stereo")),
        session.declare_subscriber(KEYS.bench("done"), lambda _s: done.set()),
    ]
    token = session.liveliness().declare_token(KEYS.alive("bench-sub"))
    done.wait(120)
    print(json.dumps(latencies), flush=True)
    token.undeclare()
    for sub in subs:
        sub.undeclare()
    session.close()
    return 0


def _wait_for_subscriber(session: zenoh.Session, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if list(session.liveliness().get(KEYS.alive("bench-sub"), timeout=1.0)):
            return
        time.sleep(0.05)
    raise RuntimeError("benchmark subscriber did not come up")


def _send(publisher: zenoh.Publisher, count: int, size: int, period_s: float) -> None:
    padding = bytes(size - STAMP.size)
    next_t = time.perf_counter()
    for seq in range(count):
        publisher.put(STAMP.pack(time.monotonic_ns(), seq) + padding)
        next_t += period_s
        delay = next_t - time.perf_counter()
        if delay > 0:
            time.sleep(delay)


def run(quick: bool = False) -> list[Figure]:
    small_n, stereo_n = (300, 40) if quick else (3000, 300)
    stereo_size = 320 * 240 * 3 * 2 + 2048
    with router_process() as endpoint:
        sub = Child(python_module("bench.zenoh_latency", "--sub", endpoint), name="bench-sub")
        session = open_client(endpoint)
        try:
            _wait_for_subscriber(session)
            small = session.declare_publisher(KEYS.bench("small"), express=True)
            stereo = session.declare_publisher(KEYS.bench("stereo"), express=True)
            if not (wait_for_subscribers(small) and wait_for_subscribers(stereo)):
                raise RuntimeError("benchmark subscriber never matched")
            _send(small, small_n, 100, 0.001)
            _send(stereo, stereo_n, stereo_size, 0.05)
            time.sleep(0.2)
            session.put(KEYS.bench("done"), b"")
            line = sub.wait_for_line("{", 60)
            latencies = json.loads(line)
        finally:
            session.close()
            sub.stop()
    s, p = latencies["small"], latencies["stereo"]
    lost = f"{small_n - len(s)} small and {stereo_n - len(p)} stereo lost"
    return [
        Figure("zenoh.small_p50_ms", percentile(s, 0.5), "ms", "<= 0.5", note=f"100 B at 1 kHz, n={small_n}; {lost}"),
        Figure("zenoh.small_p99_ms", percentile(s, 0.99), "ms", "<= 2"),
        Figure("zenoh.stereo_pair_p50_ms", percentile(p, 0.5), "ms", "<= 3",
               note=f"{stereo_size / 1024:.0f} KiB (two 320x240 rgb8) at 20 Hz, transport only, n={stereo_n}"),
        Figure("zenoh.stereo_pair_p99_ms", percentile(p, 0.99), "ms"),
    ]


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="subscriber side of the Zenoh latency benchmark")
    parser.add_argument("--sub", metavar="ENDPOINT", required=True)
    sys.exit(_subscriber(parser.parse_args().sub))
