"""A stereo pair's left image as a ``sensor_msgs/Image`` payload of its own, cut out of the pair's CDR.

``lagr_msgs/StereoPair`` starts with a header and then the left ``sensor_msgs/Image``. Nothing in an Image
is aligned to more than 4 bytes and the image starts 4-aligned, so its bytes in the pair are, byte for byte,
its CDR as a message of its own: the left image reaches ROS 2 as a slice of the pair, never decoded and
encoded again. Only the lengths are read, to find where it ends.
"""

from __future__ import annotations

import struct

from lagr.wire.messages import CDR_LE_HEADER

_U32 = struct.Struct("<I")
HEADER_BYTES = 4  # the CDR encapsulation header


class SpanError(ValueError):
    """The bytes are not a little-endian StereoPair whose lengths fit the payload."""


def _align4(offset: int) -> int:
    return (offset + 3) & ~3


def _skip_sequence(body: memoryview, offset: int, what: str) -> int:
    """Past a length-prefixed run of bytes (a string, or ``uint8[]`` such as the image data)."""
    offset = _align4(offset)
    if offset + 4 > len(body):
        raise SpanError(f"truncated before the {what}'s length")
    (length,) = _U32.unpack_from(body, offset)
    end = offset + 4 + length
    if end > len(body):
        raise SpanError(f"the {what} of {length} bytes runs past the payload's end")
    return end


def _skip_header(body: memoryview, offset: int) -> int:
    return _skip_sequence(body, _align4(offset) + 8, "frame id")  # stamp (sec, nanosec), then frame_id


def _skip_image(body: memoryview, offset: int) -> int:
    offset = _skip_header(body, offset)
    offset = _align4(offset) + 8  # height, width
    offset = _skip_sequence(body, offset, "encoding")
    offset = _align4(offset + 1) + 4  # is_bigendian, then step
    return _skip_sequence(body, offset, "image data")


def left_image(stereo_pair_cdr: bytes) -> bytes:
    """The pair's left image as a ``sensor_msgs/Image`` CDR payload."""
    if stereo_pair_cdr[:4] != CDR_LE_HEADER:
        raise SpanError("not a little-endian CDR payload")
    body = memoryview(stereo_pair_cdr)[HEADER_BYTES:]
    start = _align4(_skip_header(body, 0))
    end = _skip_image(body, start)
    return CDR_LE_HEADER + body[start:end]
