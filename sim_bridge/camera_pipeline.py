"""The simulator's cameras as a pipeline: render on a worker thread, publish at a fixed sim delay.

Rendering a stereo pair takes longer than a 10 ms tick, and in lock-step every
host waits while the simulator works. So a pair captured at sim time t (the
robot's pose then) is rendered and encoded on one worker thread while the
simulator ticks on, and is handed back for publishing at the first tick at or
after t + ``latency_s`` — stamped t, as a camera's frame arrives a little after
its exposure. The delay is in sim time, so it is the same however loaded the
machine is; if the worker is not done by then, the simulator waits for it.
With a latency of 0 a pair is published in the tick that captured it.
"""

from __future__ import annotations

import os
import threading
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor

# Ticks are 10 ms apart; a capture is due at the tick whose time reaches its
# publish time, give or take float rounding.
_EPS_S = 1e-9

Render = Callable[[], list[bytes]]
RENDER_NICE = 10


def _yield_to_ticks() -> None:
    """Run the render thread at a lower priority: it has until the publish tick, the tick loop has no slack."""
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), RENDER_NICE)
    except (OSError, AttributeError):
        pass  # not Linux, or not allowed: renders still run, only with less slack for the tick loop


class CameraPipeline:
    def __init__(self, latency_s: float) -> None:
        self.latency_s = latency_s
        # One worker: renders happen in capture order and share one noise generator.
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="render", initializer=_yield_to_ticks)
        self._in_flight: deque[tuple[float, str, Future[list[bytes]]]] = deque()

    def capture(self, t: float, pair: str, render: Render) -> None:
        """Start rendering ``pair`` as seen at ``t``; ``render`` returns the encoded messages."""
        self._in_flight.append((t + self.latency_s, pair, self._worker.submit(render)))

    def due(self, t: float) -> list[tuple[str, list[bytes]]]:
        """The pairs to publish at tick ``t``, in capture order (waits for unfinished ones)."""
        ready = []
        while self._in_flight and self._in_flight[0][0] <= t + _EPS_S:
            _, pair, future = self._in_flight.popleft()
            ready.append((pair, future.result()))
        return ready

    def close(self) -> None:
        self._worker.shutdown(wait=True, cancel_futures=True)
