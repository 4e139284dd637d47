"""``lagr bag recover``: a complete, indexed copy of a truncated recording.

A recorder that was killed leaves chunks but no summary or index; every
record up to where the file breaks off is read in order and written again
by a fresh writer, which adds the summary and index on close.
"""

from __future__ import annotations

from pathlib import Path

from bag.mcap_io import McapSink, stream_messages


def recover(source: Path, target: Path) -> tuple[int, bool]:
    """Copy every readable message from ``source`` into ``target``; (count, was truncated)."""
    if source.resolve() == target.resolve():
        raise ValueError("recover writes a new file: give an output path other than the input")
    report: dict = {}
    sink = McapSink(target)
    try:
        for m in stream_messages(source, report=report):
            sink.write(m.key, m.typename, m.data, m.log_time_ns, m.publish_time_ns)
    finally:
        sink.close()
    return sink.messages, bool(report.get("truncated"))
