"""The wire codec: ROS 2 message types serialised as CDR with rosbags.

One typestore holds the standard ROS 2 types plus the project's own
``lagr_msgs`` definitions (the ``.msg`` files beside this module), so every
payload on Zenoh is a ROS 2 CDR message and every recording is a standard ROS 2
MCAP. The Zenoh encoding of a sample names its type:
``application/cdr;<type>``.

Decoding never raises anything but :class:`DecodeError`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cache
from importlib import resources
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.base import Nodetype

ENCODING_PREFIX = "application/cdr;"
# The 4-byte CDR encapsulation header of a little-endian payload, what every sender of ours writes.
CDR_LE_HEADER = b"\x00\x01\x00\x00"

# The standard types the wire contract uses, beside every lagr_msgs type.
STANDARD_WIRE_TYPES = (
    "builtin_interfaces/msg/Time",
    "std_msgs/msg/Header",
    "std_msgs/msg/String",
    "sensor_msgs/msg/Image",
    "sensor_msgs/msg/CameraInfo",
    "sensor_msgs/msg/Imu",
    "sensor_msgs/msg/NavSatFix",
    "nav_msgs/msg/Odometry",
    "nav_msgs/msg/OccupancyGrid",
    "nav_msgs/msg/Path",
    "geometry_msgs/msg/TwistStamped",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PointStamped",
    "rosgraph_msgs/msg/Clock",
    "diagnostic_msgs/msg/DiagnosticArray",
    "visualization_msgs/msg/MarkerArray",
)


class DecodeError(ValueError):
    """A payload is not a valid CDR message of the expected type.

    Raised for garbage, truncated payloads, payloads of another type, a
    wrong Zenoh encoding, and unknown type names. It is the only exception
    :func:`decode` and :func:`decode_sample` raise.
    """


def _project_msg_sources() -> dict[str, str]:
    folder = resources.files("lagr.wire") / "msgs" / "lagr_msgs" / "msg"
    return {
        f"lagr_msgs/msg/{entry.name.removesuffix('.msg')}": entry.read_text()
        for entry in folder.iterdir()
        if entry.name.endswith(".msg")
    }


@cache
def typestore():
    """The one typestore: ROS 2 Jazzy plus lagr_msgs."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict = {}
    for name, text in sorted(_project_msg_sources().items()):
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


def project_types() -> tuple[str, ...]:
    return tuple(sorted(_project_msg_sources()))


def wire_types() -> tuple[str, ...]:
    """Every type that may travel on the wire."""
    return STANDARD_WIRE_TYPES + project_types()


def msg_class(typename: str):
    try:
        return typestore().types[typename]
    except KeyError:
        raise DecodeError(f"unknown message type {typename!r}") from None


@cache
def message_definition(typename: str) -> str:
    """The full ROS 2 message definition (dependencies concatenated the way
    rosbag2 writes them) — the ``ros2msg`` schema of an MCAP channel."""
    try:
        text, _ = typestore().generate_msgdef(typename, ros_version=2)
    except Exception as exc:  # rosbags raises several kinds for unknown names
        raise DecodeError(f"unknown message type {typename!r}") from exc
    return text


def encoding_for(typename: str) -> str:
    return ENCODING_PREFIX + typename


def type_from_encoding(encoding: str) -> str | None:
    """The type named by a Zenoh encoding string, or None if it names none."""
    if encoding.startswith(ENCODING_PREFIX):
        return encoding[len(ENCODING_PREFIX):]
    return None


def encode(msg: Any) -> bytes:
    """Serialise a message object to little-endian CDR."""
    return bytes(typestore().serialize_cdr(msg, msg.__msgtype__))


def decode(payload: bytes | bytearray | memoryview, typename: str) -> Any:
    """Deserialise CDR bytes as ``typename``; raise DecodeError otherwise."""
    store = typestore()
    if typename not in store.types:
        raise DecodeError(f"unknown message type {typename!r}")
    raw = bytes(payload)
    if len(raw) < 4 or raw[:2] not in (b"\x00\x00", b"\x00\x01"):
        raise DecodeError(f"not a valid {typename}: no CDR encapsulation header")
    msgdef = store.get_msgdef(typename)
    func = msgdef.deserialize_cdr_le if raw[1] else msgdef.deserialize_cdr_be
    body = raw[4:]
    try:
        message, end = func(body, 0, msgdef.cls, store)
    except Exception as exc:  # rosbags raises many kinds on garbage
        raise DecodeError(f"not a valid {typename}: {exc}") from None
    # rosbags slices strings without checking their length, so a truncated
    # payload can "decode"; the end position tells. Up to 3 bytes of padding
    # may follow the last field.
    if end > len(body):
        raise DecodeError(f"not a valid {typename}: payload truncated ({len(raw)} bytes, needs {end + 4})")
    if end + 3 < len(body):
        raise DecodeError(f"not a valid {typename}: {len(body) - end} bytes beyond the message")
    return message


def prepare(typename: str) -> None:
    """Build ``typename``'s CDR serialiser and deserialiser now instead of at its first use.

    rosbags generates them the first time a type is encoded or decoded, 10-17 ms a type on this
    machine. A host prepares what it subscribes to and publishes while it sets up, so that its
    first sample of each is not late: the low-level host's first command reached the bus 7-43 ms
    after it was sent, against about 1 ms for every later one. DecodeError for an unknown type.
    """
    store = typestore()
    if typename not in store.types:
        raise DecodeError(f"unknown message type {typename!r}")
    store.get_msgdef(typename)


def decode_sample(payload: bytes | memoryview, encoding: str, typename: str) -> Any:
    """Decode a Zenoh sample whose encoding must name ``typename``."""
    named = type_from_encoding(encoding)
    if named != typename:
        raise DecodeError(f"expected {typename}, sample is encoded as {encoding!r}")
    return decode(payload, typename)


# --- construction helpers -------------------------------------------------

_BASE_DEFAULTS: dict[str, Any] = {
    "bool": False,
    "string": "",
    "float32": 0.0,
    "float64": 0.0,
}

_NUMPY_DTYPES = {
    "bool": np.bool_,
    "byte": np.uint8,
    "char": np.uint8,
    "int8": np.int8,
    "uint8": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}


def _default_maker(desc: tuple) -> Callable[[], Any]:
    """A function that makes a field's zero value afresh (arrays and messages are mutable)."""
    kind, detail = desc
    if kind == Nodetype.NAME:
        return lambda: default(detail)
    if kind == Nodetype.BASE:
        value = _BASE_DEFAULTS.get(detail[0], 0)  # immutable: shared
        return lambda: value
    inner, length = detail
    if inner[0] == Nodetype.BASE and inner[1][0] != "string":
        dtype, n = _NUMPY_DTYPES[inner[1][0]], length if kind == Nodetype.ARRAY else 0
        return lambda: np.zeros(n, dtype=dtype)
    if kind == Nodetype.ARRAY:
        make = _default_maker(inner)
        return lambda: [make() for _ in range(length)]
    return list


@cache
def _field_makers(typename: str) -> tuple[tuple[tuple[str, Callable[[], Any]], ...], frozenset[str]]:
    _, fielddefs = typestore().fielddefs[typename]
    makers = tuple((name, _default_maker(desc)) for name, desc in fielddefs)
    return makers, frozenset(name for name, _ in makers)


def default(typename: str, **fields: Any) -> Any:
    """A message of ``typename`` with zero values, overridden by ``fields``.

    Hosts build hundreds a second (the low-level host's CAN frames, odometry and
    IMU): the field makers are worked out once per type, and a field given is not
    made at all.
    """
    cls = msg_class(typename)
    makers, names = _field_makers(typename)
    unknown = fields.keys() - names
    if unknown:
        raise TypeError(f"{typename} has no field(s) {sorted(unknown)}")
    return cls(**{name: fields[name] if name in fields else make() for name, make in makers})


def stamp_parts(t: float) -> tuple[int, int]:
    """``(sec, nanosec)`` of a builtin_interfaces/Time for ``t`` seconds (0 for a time that is
    not finite or negative)."""
    if not math.isfinite(t) or t < 0:
        return 0, 0
    sec = int(t)
    nanosec = int(round((t - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return sec, nanosec


def time_msg(t: float) -> Any:
    """builtin_interfaces/Time for ``t`` seconds."""
    sec, nanosec = stamp_parts(t)
    return msg_class("builtin_interfaces/msg/Time")(sec=sec, nanosec=nanosec)


def seconds(stamp: Any) -> float:
    """Seconds of a builtin_interfaces/Time."""
    return stamp.sec + stamp.nanosec * 1e-9


def header(t: float, frame_id: str = "") -> Any:
    return msg_class("std_msgs/msg/Header")(stamp=time_msg(t), frame_id=frame_id)
