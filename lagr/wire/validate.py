"""Plausibility checks on decoded messages, applied by every host to what it receives.

Decoding catches garbage that is not CDR of the expected type. What decodes
can still be poison: NaN or infinite numbers, arrays far larger than any
publisher sends, an image whose data does not match its size, a stamp decades
away from the receiver's clock. :func:`problem` names the first such defect
(or returns None); :class:`lagr.hosting.host.Host` drops and counts those samples as
``rejected``, so no handler ever sees them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

MAX_ARRAY = 2_000_000  # elements: more than a 640x480 RGB image's bytes
MAX_IMAGE_PIXELS = 1920 * 1080
STAMP_WINDOW_S = 3600.0
IMAGE = "sensor_msgs/msg/Image"  # a stamp this far from the receiver's clock is not of this run


def _stamp(msg: Any) -> float | None:
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is None:
        return None
    return stamp.sec + stamp.nanosec * 1e-9


def _fields(msg: Any, path: str = ""):
    for name in getattr(msg, "__dataclass_fields__", {}):
        if name == "__msgtype__":
            continue
        value = getattr(msg, name)
        yield f"{path}{name}", value
        if hasattr(value, "__dataclass_fields__"):
            yield from _fields(value, f"{path}{name}.")
        elif isinstance(value, list):
            for i, item in enumerate(value[:64]):  # lists of messages (poses of a path): a sample is enough
                if hasattr(item, "__dataclass_fields__"):
                    yield from _fields(item, f"{path}{name}[{i}].")


def problem(msg: Any, now: float | None = None) -> str | None:
    """What makes ``msg`` implausible, or None. ``now``: the receiver's clock (a simulated clock that has not
    started reads 0: sim time starts there, so a stamp hours from it is as implausible then as later)."""
    t = _stamp(msg)
    if t is not None and t != 0.0:  # 0 is "unstamped", which some tools send
        if t < 0:
            return f"negative stamp {t:.0f} s"
        if now is not None and abs(t - now) > STAMP_WINDOW_S:
            return f"stamp {t:.0f} s is {abs(t - now):.0f} s from the clock"
    for name, value in _fields(msg):
        if isinstance(value, float):
            if not math.isfinite(value):
                return f"{name} is {value}"
        elif isinstance(value, np.ndarray):
            if value.size > MAX_ARRAY:
                return f"{name} has {value.size} elements"
            if value.dtype.kind == "f" and not np.isfinite(value).all():
                return f"{name} holds non-finite values"
        elif isinstance(value, list) and len(value) > MAX_ARRAY:
            return f"{name} has {len(value)} elements"
    return _image_problem(msg)


def _images(msg: Any):
    if getattr(msg, "__msgtype__", "") == IMAGE:
        yield "image", msg
    for name, value in _fields(msg):
        if getattr(value, "__msgtype__", "") == IMAGE:
            yield name, value


def _image_problem(msg: Any) -> str | None:
    for name, value in _images(msg):
        if value.width * value.height > MAX_IMAGE_PIXELS:
            return f"{name} says {value.width}x{value.height}"
        if len(value.data) != value.step * value.height:
            return f"{name} holds {len(value.data)} bytes, not step x height = {value.step * value.height}"
    return None
