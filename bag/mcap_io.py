"""MCAP files in the ROS 2 profile: writing raw CDR payloads, reading them back.

The payloads on Zenoh already are ROS 2 CDR, so the writer stores them as
they came: one channel per Zenoh key (topic ``/<key>``, the key also in the
channel's metadata), one ``ros2msg`` schema per type with its complete
definition, ZSTD-compressed chunks. :func:`read_messages` yields what a
recording holds in log-time order, from an indexed file or — when the index
is missing — by streaming records from the start.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from lagr.wire import messages

PROFILE = "ros2"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
LIBRARY = "lagr-record"


MAGIC = b"\x89MCAP0\r\n"


class NotMcap(ValueError):
    """The file does not start like an MCAP file."""


def check_magic(path: Path) -> None:
    with open(path, "rb") as f:
        start = f.read(len(MAGIC))
    if start != MAGIC:
        raise NotMcap(f"{path}: not an MCAP file (it does not start with the MCAP magic bytes)")


def topic_for(key: str) -> str:
    return "/" + key


def key_for(channel: Channel) -> str:
    return channel.metadata.get("zenoh_key") or channel.topic.lstrip("/")


class McapSink:
    """Writes (key, type, CDR payload, time) to an MCAP file; not thread-safe."""

    def __init__(self, output: Path | IO[bytes], chunk_size: int = 4 * 1024 * 1024,
                 compression: str = "zstd") -> None:
        self._file = open(output, "wb") if isinstance(output, (str, Path)) else output  # noqa: SIM115
        self._owns_file = isinstance(output, (str, Path))
        kind = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[compression]
        self.writer = Writer(self._file, chunk_size=chunk_size, compression=kind)
        self.writer.start(profile=PROFILE, library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._sequence: dict[int, int] = {}
        self.messages = 0
        self.closed = False

    def _schema(self, typename: str) -> int:
        if typename not in self._schemas:
            definition = messages.message_definition(typename)
            self._schemas[typename] = self.writer.register_schema(
                name=typename, encoding=SCHEMA_ENCODING, data=definition.encode())
        return self._schemas[typename]

    def _channel(self, key: str, typename: str) -> int:
        channel_key = f"{key}\0{typename}"
        if channel_key not in self._channels:
            self._channels[channel_key] = self.writer.register_channel(
                topic=topic_for(key), message_encoding=MESSAGE_ENCODING, schema_id=self._schema(typename),
                metadata={"zenoh_key": key})
        return self._channels[channel_key]

    def write(self, key: str, typename: str, payload: bytes, log_time_ns: int, publish_time_ns: int | None = None
              ) -> None:
        channel = self._channel(key, typename)
        sequence = self._sequence.get(channel, 0)
        self._sequence[channel] = sequence + 1
        self.writer.add_message(channel_id=channel, log_time=log_time_ns, data=payload,
                                publish_time=log_time_ns if publish_time_ns is None else publish_time_ns,
                                sequence=sequence)
        self.messages += 1

    def flush(self) -> None:
        """Close the chunk in progress and push it to the file (crash safety)."""
        self.writer.flush()

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.writer.finish()  # summary and index
        if self._owns_file:
            self._file.close()


@dataclass
class Recorded:
    key: str
    typename: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int


def read_messages(path: Path, start_ns: int | None = None) -> Iterator[Recorded]:
    """Every message in log-time order (an unindexed file is streamed as written)."""
    check_magic(path)
    with open(path, "rb") as f:
        try:
            reader = make_reader(f)
            summary = reader.get_summary()
        except McapError:
            summary = None
        if summary is not None and summary.chunk_indexes:
            for schema, channel, message in reader.iter_messages(start_time=start_ns, log_time_order=True):
                yield Recorded(key_for(channel), schema.name if schema else "", message.data, message.log_time,
                               message.publish_time)
            return
    yield from sorted(stream_messages(path, start_ns), key=lambda m: m.log_time_ns)


def stream_messages(path: Path, start_ns: int | None = None, report: dict | None = None) -> Iterator[Recorded]:
    """Messages in file order, reading records until the file ends or breaks off.

    ``report`` (if given) gets ``truncated`` (True when the file broke off
    mid-record, as a killed recorder leaves it) and ``error``.
    """
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    check_magic(path)
    if report is not None:
        report.update(truncated=False, error="")
    with open(path, "rb") as f:
        records = StreamReader(f, skip_magic=False).records
        while True:
            try:
                record = next(records)
            except StopIteration:
                return
            except Exception as exc:  # the file breaks off mid-record: keep everything before it
                if report is not None:
                    report.update(truncated=True, error=f"{type(exc).__name__}: {exc}")
                return
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None or (start_ns is not None and record.log_time < start_ns):
                    continue
                schema = schemas.get(channel.schema_id)
                yield Recorded(key_for(channel), schema.name if schema else "", record.data, record.log_time,
                               record.publish_time)
