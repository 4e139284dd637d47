"""CDR of the low-level host's 50 Hz pose and IMU messages, packed with :mod:`struct`.

``nav_msgs/Odometry`` and ``sensor_msgs/Imu`` are, past their header, a fixed
run of float64s. The low-level host sends one of each every 20 ms; through
rosbags' generated serialiser each cost about 230 and 180 µs of CPU on this
machine when run cold, as it is at 50 Hz (7 and 6 µs warm, in a loop), a
sixth of the host's share of a core. With the frame names fixed per
publisher, the whole message is one :class:`struct.Struct`: byte for byte what
rosbags writes (``tests/test_pose_cdr.py`` holds them to it), so every reader,
recorder and Foxglove sees the same samples. Every other message, and these
from any other host, stay with rosbags.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

from lagr.wire import messages

ODOMETRY_TYPE = "nav_msgs/msg/Odometry"
IMU_TYPE = "sensor_msgs/msg/Imu"
# float64s after the header (and the child frame): pose (position, orientation), its 6×6
# covariance, twist (linear, angular), its 6×6 covariance.
ODOMETRY_FLOATS = 3 + 4 + 36 + 3 + 3 + 36
# orientation, its 3×3 covariance, angular velocity, its covariance, linear acceleration, its covariance
IMU_FLOATS = 4 + 9 + 3 + 9 + 3 + 9


def _layout(frame_ids: Sequence[str], floats: int) -> struct.Struct:
    """A header stamp, the strings ``frame_ids`` and then ``floats`` float64s, aligned as CDR
    aligns them (a string's length to 4, a float64 to 8, counted from after the 4-byte
    encapsulation header), behind that header."""
    fmt, offset = "<4siI", 8  # encapsulation; header.stamp.sec, .nanosec
    for name in frame_ids:
        size = len(name.encode()) + 1  # with its NUL
        padding = -offset % 4
        fmt += f"{padding}xI{size}s"
        offset += padding + 4 + size
    return struct.Struct(fmt + f"{-offset % 8}x{floats}d")


class FixedCdr:
    """Packs one message type whose frame names never change: ``pack(t, *floats)`` is its payload."""

    def __init__(self, frame_ids: Sequence[str], floats: int) -> None:
        self._struct = _layout(frame_ids, floats)
        self._names: tuple[object, ...] = ()
        for name in frame_ids:
            encoded = name.encode() + b"\0"
            self._names += (len(encoded), encoded)
        self.floats = floats

    def pack(self, t: float, *floats: float) -> bytes:
        """The message stamped ``t`` (seconds) with ``floats`` in their fields' order; struct.error
        if there are not exactly as many as the type has."""
        sec, nanosec = messages.stamp_parts(t)
        return self._struct.pack(messages.CDR_LE_HEADER, sec, nanosec, *self._names, *floats)


def odometry(frame_id: str, child_frame_id: str) -> FixedCdr:
    """``nav_msgs/Odometry`` in ``frame_id`` of ``child_frame_id``."""
    return FixedCdr((frame_id, child_frame_id), ODOMETRY_FLOATS)


def imu(frame_id: str) -> FixedCdr:
    """``sensor_msgs/Imu`` in ``frame_id``."""
    return FixedCdr((frame_id,), IMU_FLOATS)
