"""CDR of the CAN frames on Zenoh, straight to and from python-can frames.

``lagr_msgs/CanFrame`` and ``lagr_msgs/CanFrameBatch`` are the Zenoh CAN bus's
wire types (:mod:`lagr.vehicle.can_zenoh`). Through rosbags' generic codec each frame
became a message object (a header, a stamp, a numpy array) and then a
``can.Message``: 120 µs of the low-level host's CPU for each 8-frame bus cycle
it received and 70 µs for each drive frame it sent, a tenth of its share of a
core. The types are fixed, so this packs and unpacks their bytes with
:mod:`struct` in one pass, byte for byte what rosbags writes and reads
(``tests/test_can_cdr.py`` holds them to it). Every other type, and these types
as message objects (recordings, ``bag export-can``), stay with rosbags;
:func:`frame_to_msg` and :func:`msg_to_frame` convert between the two.

Little-endian CDR is written and read; a big-endian payload, which no sender of
ours makes, is read through rosbags. Decoding raises only
:class:`lagr.wire.messages.DecodeError`.
"""

from __future__ import annotations

import struct
import time
from typing import Any

import can
import numpy as np

from lagr.wire import messages

FRAME_TYPE = "lagr_msgs/msg/CanFrame"
BATCH_TYPE = "lagr_msgs/msg/CanFrameBatch"
FD_FRAME_TYPE = "lagr_msgs/msg/CanFdFrame"
_CAN_FRAME = messages.msg_class(FRAME_TYPE)
FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)

_COUNT = struct.Struct("<I")
_STAMP_AND_NAME = struct.Struct("<iII")  # header.stamp.sec, .nanosec, length of header.frame_id (with its NUL)
_BODY = struct.Struct("<I???B8s")  # id, is_rtr, is_extended, is_error, dlc, data
_SMALLEST_FRAME = _STAMP_AND_NAME.size + 4 + _BODY.size  # a 1-byte (empty) frame_id, padded to 4


def _header_of(frame: can.Message) -> tuple[float, str]:
    """The stamp and frame_id a frame goes out with: now if it has no stamp, its channel if named."""
    return frame.timestamp or time.time(), frame.channel if isinstance(frame.channel, str) else ""


def _received(stamp: float, can_id: int, is_extended: bool, is_rtr: bool, is_error: bool, dlc: int, data: bytes,
              channel: str, is_rx: bool) -> can.Message:
    """The python-can frame a received CanFrame's fields make: classic CAN, at most 8 data bytes."""
    dlc = min(dlc, 8)
    return can.Message(timestamp=stamp, arbitration_id=can_id, is_extended_id=is_extended, is_remote_frame=is_rtr,
                       is_error_frame=is_error, dlc=dlc, data=data[:dlc], channel=channel, is_rx=is_rx)


def frame_to_msg(frame: can.Message) -> Any:
    """A python-can frame as a ``lagr_msgs/CanFrame`` message (data zero-padded to 8 bytes, read-only)."""
    payload = bytes(frame.data or b"")[:8]
    return _CAN_FRAME(
        header=messages.header(*_header_of(frame)),
        id=frame.arbitration_id,
        is_rtr=bool(frame.is_remote_frame),
        is_extended=bool(frame.is_extended_id),
        is_error=bool(frame.is_error_frame),
        dlc=int(frame.dlc),
        data=np.frombuffer(payload.ljust(8, b"\0"), dtype=np.uint8),
    )


def msg_to_frame(msg: Any, channel: str, is_rx: bool = True) -> can.Message:
    """A ``lagr_msgs/CanFrame`` message as a python-can frame on ``channel``."""
    return _received(messages.seconds(msg.header.stamp), int(msg.id), bool(msg.is_extended), bool(msg.is_rtr),
                     bool(msg.is_error), int(msg.dlc), bytes(np.asarray(msg.data, dtype=np.uint8)), channel, is_rx)


def _pack(frame: can.Message, out: list[bytes], offset: int) -> int:
    """Append ``frame``'s CDR to ``out`` (it starts at body ``offset``, a multiple of 4); the new offset."""
    stamp, frame_id = _header_of(frame)
    sec, nanosec = messages.stamp_parts(stamp)
    name = frame_id.encode() + b"\0"
    padding = -(offset + _STAMP_AND_NAME.size + len(name)) % 4
    data = bytes(frame.data or b"")[:8]
    out.append(_STAMP_AND_NAME.pack(sec, nanosec, len(name)))
    out.append(name + b"\0" * padding)
    out.append(_BODY.pack(frame.arbitration_id, bool(frame.is_remote_frame), bool(frame.is_extended_id),
                          bool(frame.is_error_frame), int(frame.dlc) & 0xFF, data))
    return offset + _STAMP_AND_NAME.size + len(name) + padding + _BODY.size


def encode_frame(frame: can.Message) -> bytes:
    """``frame`` as a ``lagr_msgs/CanFrame`` payload (data zero-padded to 8 bytes)."""
    out = [messages.CDR_LE_HEADER]
    _pack(frame, out, 0)
    return b"".join(out)


def encode_batch(frames: list[can.Message]) -> bytes:
    """``frames`` as one ``lagr_msgs/CanFrameBatch`` payload."""
    out = [messages.CDR_LE_HEADER, _COUNT.pack(len(frames))]
    offset = _COUNT.size
    for frame in frames:
        offset = _pack(frame, out, offset)
    return b"".join(out)


def _unpack(body: bytes, offset: int, channel: str, is_rx: bool) -> tuple[can.Message, int]:
    sec, nanosec, name_length = _STAMP_AND_NAME.unpack_from(body, offset)
    if name_length == 0:
        raise struct.error("a CDR string has at least its NUL")
    offset += _STAMP_AND_NAME.size + name_length  # frame_id: the bus names the channel itself
    offset += -offset % 4
    can_id, is_rtr, is_extended, is_error, dlc, data = _BODY.unpack_from(body, offset)
    frame = _received(sec + nanosec * 1e-9, can_id, is_extended, is_rtr, is_error, dlc, data, channel, is_rx)
    return frame, offset + _BODY.size


def decode_frames(payload: bytes, batch: bool, channel: str, is_rx: bool = True) -> list[can.Message]:
    """The python-can frames of a ``CanFrameBatch`` (``batch``) or ``CanFrame`` payload, as
    :func:`msg_to_frame` makes them; DecodeError if it is not one."""
    typename = BATCH_TYPE if batch else FRAME_TYPE
    if payload[:4] != messages.CDR_LE_HEADER:  # rare: whatever the header, rosbags decides
        msg = messages.decode(payload, typename)
        return [msg_to_frame(one, channel, is_rx) for one in (msg.frames if batch else [msg])]
    body = payload[4:]
    try:
        if batch:
            (count,) = _COUNT.unpack_from(body, 0)
            if count * _SMALLEST_FRAME > len(body):
                raise struct.error(f"{count} frames cannot fit in {len(body)} bytes")
            offset, frames = _COUNT.size, []
            for _ in range(count):
                frame, offset = _unpack(body, offset, channel, is_rx)
                frames.append(frame)
        else:
            frame, offset = _unpack(body, 0, channel, is_rx)
            frames = [frame]
    except struct.error as exc:
        raise messages.DecodeError(f"not a valid {typename}: {exc}") from None
    if offset + 3 < len(body):  # CDR may pad the end to 4 bytes, no more
        raise messages.DecodeError(f"not a valid {typename}: {len(body) - offset} bytes beyond the message")
    return frames


# CAN FD frames are few (no base of ours sends them at 50 Hz): they go through rosbags' codec.

def encode_fd_frame(frame: can.Message) -> bytes:
    """A CAN FD ``frame`` as a ``lagr_msgs/CanFdFrame`` payload; ValueError if its length is not an FD one."""
    data = bytes(frame.data or b"")
    if len(data) not in FD_LENGTHS:
        raise ValueError(f"a CAN FD frame carries one of {FD_LENGTHS} bytes, not {len(data)}")
    return messages.encode(messages.default(
        FD_FRAME_TYPE, header=messages.header(*_header_of(frame)), id=frame.arbitration_id,
        is_extended=bool(frame.is_extended_id), is_error=bool(frame.is_error_frame),
        bitrate_switch=bool(frame.bitrate_switch), error_state_indicator=bool(frame.error_state_indicator),
        dlc=len(data), data=np.frombuffer(data, dtype=np.uint8)))


def decode_fd_frame(payload: bytes, channel: str, is_rx: bool = True) -> can.Message:
    """The python-can frame of a ``CanFdFrame`` payload; DecodeError if it is not one."""
    msg = messages.decode(payload, FD_FRAME_TYPE)
    data = bytes(np.asarray(msg.data, dtype=np.uint8))
    if len(data) not in FD_LENGTHS or int(msg.dlc) != len(data):
        raise messages.DecodeError(f"not a valid {FD_FRAME_TYPE}: {len(data)} data bytes, dlc {int(msg.dlc)}")
    return can.Message(timestamp=messages.seconds(msg.header.stamp), arbitration_id=int(msg.id),
                       is_extended_id=bool(msg.is_extended), is_error_frame=bool(msg.is_error), is_fd=True,
                       bitrate_switch=bool(msg.bitrate_switch), error_state_indicator=bool(msg.error_state_indicator),
                       dlc=len(data), data=data, channel=channel, is_rx=is_rx)
