"""``lagr bag add-view``: a copy of a recording with the viewer topics added,
so Foxglove shows it with the same layout as ``lagr view`` live."""

from __future__ import annotations

from pathlib import Path

from bag.mcap_io import McapSink, read_messages
from bag.view_topics import ViewDeriver
from lagr.wire.keys import Keys


def add_view(source: Path, target: Path, ns: str | None = None) -> tuple[int, int]:
    """Copy ``source`` to ``target`` plus derived topics; (messages copied, derived added)."""
    if source.resolve() == target.resolve():
        raise ValueError("add-view writes a new file: give an output path other than the input")
    deriver = ViewDeriver(Keys.resolve(ns))
    sink = McapSink(target)
    copied = added = 0
    try:
        for m in read_messages(source):
            sink.write(m.key, m.typename, m.data, m.log_time_ns, m.publish_time_ns)
            copied += 1
            for key, typename, data in deriver.feed(m.key, m.typename, m.data):
                sink.write(key, typename, data, m.log_time_ns)
                added += 1
    finally:
        sink.close()
    return copied, added
