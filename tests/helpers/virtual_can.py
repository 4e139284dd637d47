"""A test clock and two ends of one python-can ``virtual`` bus: the host's and the vehicle's."""

from __future__ import annotations

import uuid
from collections.abc import Iterator
from contextlib import contextmanager

import can


class FakeTime:
    """A clock the test moves by hand (``t``)."""

    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


@contextmanager
def virtual_bus_pair(prefix: str = "t") -> Iterator[tuple[can.BusABC, can.BusABC]]:
    """Two buses on a channel of their own: what one sends, the other receives."""
    channel = f"{prefix}-{uuid.uuid4()}"
    one, two = can.Bus(interface="virtual", channel=channel), can.Bus(interface="virtual", channel=channel)
    try:
        yield one, two
    finally:
        one.shutdown()
        two.shutdown()
