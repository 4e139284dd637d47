"""A process for tests/test_signals.py: its main thread takes an Event's lock over and over
(``Event.wait`` with a tiny timeout) for ``SECONDS`` while stop signals come, each of which
``lagr.hosting.signals.stop_on_signals`` turns into a call that takes the same lock. Prints ``ready``,
then ``stopped N`` (the calls made) and exits 0 — unless a signal handler deadlocked it.

``python -m tests.helpers.signal_storm SECONDS``
"""

from __future__ import annotations

import sys
import threading
import time

from lagr.hosting.signals import stop_on_signals


def main(seconds: float) -> int:
    event = threading.Event()
    calls = [0]

    def on_stop() -> None:
        calls[0] += 1
        event.set()  # the lock the main thread keeps taking
        event.clear()

    with stop_on_signals(on_stop):
        print("ready", flush=True)
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            event.wait(1e-6)
    print("stopped", calls[0], flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(float(sys.argv[1])))
