"""Stop signals (SIGINT, SIGTERM) turned into a call on a thread of their own.

A Python signal handler runs on the main thread between two bytecodes: perhaps
while that thread holds the lock inside a ``threading.Event`` (``Event.wait`` and
``Event.set`` take it) or while an earlier handler does. A handler that sets the
event itself then waits for a lock its own thread holds, for ever: a simulator
can hang so after two stop signals in quick succession, and only SIGKILL
ends it. The handler here only writes a byte to a pipe; a watcher
thread reads it and calls ``on_stop``, where taking locks is safe::

    with stop_on_signals(host.request_stop):
        host.run()
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_DONE = b"\0"  # no signal's number: the watcher's cue to end


@contextmanager
def stop_on_signals(on_stop: Callable[[], None], signals: Sequence[int] = STOP_SIGNALS) -> Iterator[None]:
    """Call ``on_stop()`` from a watcher thread after any of ``signals`` arrives inside the block.

    Signals that come together may make one call; ``on_stop`` must not mind being
    called more than once. Install from the main thread (Python's rule for signal
    handlers); the previous handlers come back at the end.
    """
    read_fd, write_fd = os.pipe()
    os.set_blocking(write_fd, False)

    def handler(signum: int, _frame) -> None:
        try:
            os.write(write_fd, bytes([signum]))
        except OSError:  # the pipe is full: stops are on their way already
            pass

    def watch() -> None:
        while True:
            data = os.read(read_fd, 64)
            if not data or _DONE in data:
                return
            on_stop()

    watcher = threading.Thread(target=watch, name="stop-signals", daemon=True)
    watcher.start()
    previous = {sig: signal.signal(sig, handler) for sig in signals}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
        os.set_blocking(write_fd, True)
        os.write(write_fd, _DONE)
        watcher.join(timeout=1.0)
        os.close(write_fd)
        if not watcher.is_alive():  # else it is still in on_stop, and reads the pipe after
            os.close(read_fd)
