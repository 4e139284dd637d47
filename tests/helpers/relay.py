"""Separate processes for the relay test (tests/test_session_runtime.py).

``python -m tests.helpers.relay relay ENDPOINT IN_KEY OUT_KEY`` opens a lossless client
session as a lock-step host does, republishes every sample it hears on IN_KEY to OUT_KEY
from its subscriber's callback, prints ``ready`` once a subscriber matches OUT_KEY (start
the counter first), and stops when its standard input closes.

``python -m tests.helpers.relay count ENDPOINT KEY N`` counts the samples on KEY,
prints ``ready``, and prints the count once it reaches N or its standard input closes.

``python -m tests.helpers.relay send ENDPOINT KEY N SIZE`` prints ``ready`` once a
subscriber matches KEY, puts N samples of SIZE bytes in a lossless session when a line
comes on its standard input, and prints how long the puts took.
"""

from __future__ import annotations

import sys
import threading
import time

from lagr.hosting.session import SessionOptions, in_arrival_order, open_session, wait_for_subscribers


def relay(endpoint: str, in_key: str, out_key: str) -> int:
    session = open_session(SessionOptions(connect=[endpoint], lossless=True))
    publisher = session.declare_publisher(out_key)

    def republish(sample) -> None:
        publisher.put(sample.payload.to_bytes())

    if not wait_for_subscribers(publisher):
        print("no subscriber", flush=True)
        return 1
    subscriber = session.declare_subscriber(in_key, in_arrival_order(republish))
    print("ready", flush=True)
    sys.stdin.read()
    subscriber.undeclare()
    session.close()
    return 0


def count(endpoint: str, key: str, wanted: str) -> int:
    session = open_session(SessionOptions(connect=[endpoint], lossless=True))
    got, lock, done, target = [0], threading.Lock(), threading.Event(), int(wanted)

    def one(_sample) -> None:
        with lock:
            got[0] += 1
            if got[0] == target:
                done.set()

    session.declare_subscriber(key, in_arrival_order(one))
    print("ready", flush=True)
    threading.Thread(target=lambda: (sys.stdin.read(), done.set()), daemon=True).start()
    done.wait()
    print(got[0], flush=True)
    session.close()
    return 0


def send(endpoint: str, key: str, wanted: str, size: str) -> int:
    session = open_session(SessionOptions(connect=[endpoint], lossless=True))
    publisher = session.declare_publisher(key)
    if not wait_for_subscribers(publisher):
        print("no subscriber", flush=True)
        return 1
    print("ready", flush=True)
    sys.stdin.readline()
    payload, started = bytes(int(size)), time.monotonic()
    for _ in range(int(wanted)):
        publisher.put(payload)
    print(f"{time.monotonic() - started:.2f}", flush=True)
    sys.stdin.read()
    session.close()
    return 0


if __name__ == "__main__":
    sys.exit({"relay": relay, "count": count, "send": send}[sys.argv[1]](*sys.argv[2:6]))
