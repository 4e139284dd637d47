"""The low-level host with a timing wrapper round each part of its work, for ``bench.lowlevel_parts``.

Run as ``python -m bench.lowlevel_parts_host OUT.json <the host's own arguments>``: it wraps the
functions named in ``PARTS`` (thread CPU of each call, apart from the wrapped parts it calls), runs
the host as ``python -m lowlevel`` would, and at exit writes per part the calls and nanoseconds, and
the span of wall time from the first wrapped call to the last.
"""

from __future__ import annotations

import atexit
import json
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

from lagr import can_cdr, can_db, can_zenoh, clock
from lowlevel import core, host, pose

# part -> (owner, attribute); the core looks its frame handlers up when it is made, after these are wrapped
PARTS: dict[str, tuple[object, str]] = {
    "clock_sample": (clock.SimClock, "_on_sample"),
    "command": (host.LowLevel, "_on_cmd"),
    "bus_drain": (can_zenoh.ZenohBus, "drain"),  # the tick takes the cycle's frame batches
    "batch_cdr_decode": (can_cdr, "decode_frames"),
    "frame_dbc_decode": (can_db, "decode"),
    "frame_dispatch": (core.LowLevelCore, "on_frame"),
    "encoders": (core.LowLevelCore, "_on_encoders"),
    "pose_predict": (pose.PoseFilter, "predict"),
    "motor_currents": (core.LowLevelCore, "_on_motor_currents"),
    "vehicle_status": (core.LowLevelCore, "_on_vehicle_status"),
    "imu_rates": (core.LowLevelCore, "_on_imu_rates"),
    "imu_out": (host.LowLevel, "_publish_imu"),
    "gps_position": (core.LowLevelCore, "_on_gps_position"),
    "gps_out": (host.LowLevel, "_publish_gps"),
    "tick": (host.LowLevel, "_tick"),
    "drive_shape": (core.LowLevelCore, "send_drive"),
    "drive_dbc_encode": (can_db, "encode"),
    "drive_bus_send": (can_zenoh.ZenohBus, "send"),
    "odom_out": (host.LowLevel, "_publish_odom"),
}


class PartTimer:
    """Calls and exclusive thread CPU per part; nested wrapped calls are their own parts' time."""

    def __init__(self) -> None:
        self.calls: dict[str, int] = dict.fromkeys(PARTS, 0)
        self.ns: dict[str, int] = dict.fromkeys(PARTS, 0)
        self.first: float | None = None
        self.last = 0.0
        self._lock = threading.Lock()
        self._local = threading.local()

    def wrap(self, part: str, function: Callable) -> Callable:
        def timed(*args, **kwargs):
            inner = getattr(self._local, "inner", None)
            if inner is None:
                inner = self._local.inner = []
            inner.append(0)
            start = time.thread_time_ns()
            try:
                return function(*args, **kwargs)
            finally:
                spent = time.thread_time_ns() - start
                nested = inner.pop()
                if inner:
                    inner[-1] += spent
                now = time.monotonic()
                with self._lock:
                    self.calls[part] += 1
                    self.ns[part] += spent - nested
                    self.first = now if self.first is None else self.first
                    self.last = now

        return timed

    def install(self) -> None:
        for part, (owner, attribute) in PARTS.items():
            setattr(owner, attribute, self.wrap(part, getattr(owner, attribute)))

    def report(self) -> dict:
        with self._lock:
            span = self.last - self.first if self.first is not None else 0.0
            return {"span_s": span, "calls": dict(self.calls), "ns": dict(self.ns)}


def main(argv: list[str]) -> int:
    if not argv:
        print("usage: python -m bench.lowlevel_parts_host OUT.json [lowlevel arguments ...]", file=sys.stderr)
        return 2
    out, host_args = Path(argv[0]), argv[1:]
    timer = PartTimer()
    timer.install()
    atexit.register(lambda: out.write_text(json.dumps(timer.report())))
    return host.main(host_args)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
