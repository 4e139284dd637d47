"""Reading a host's status sample in tests."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from deploy.processes import Child, python_module
from lagr.wire import messages, status
from lagr.wire.keys import Keys


def status_values(sample) -> dict[str, Any]:
    """A host's status sample, typed (``lagr/wire/status.py``): its fields and counters in one mapping."""
    msg = messages.decode_sample(sample.payload.to_bytes(), str(sample.encoding), status.ARRAY)
    return status.from_message(msg).values()


@contextmanager
def running_with_status(session, router: str, module: str, name: str, *args: str,
                        timeout_s: float = 30.0) -> Iterator[tuple[Child, dict[str, Any]]]:
    """``python -m module --connect router *args`` started, with its first status heard; yields the
    process and its latest status values (kept up to date), and stops it afterwards."""
    latest: dict[str, Any] = {}
    heard = threading.Event()

    def on_status(sample) -> None:
        latest.update(status_values(sample))
        heard.set()

    sub = session.declare_subscriber(Keys().status(name), on_status)
    host = Child(python_module(module, "--connect", router, *args), name=name)
    try:
        host.wait_for_line("started", timeout_s)
        assert heard.wait(10), f"no status from {name}"
        yield host, latest
    finally:
        sub.undeclare()
        host.stop()
