"""``lagr bag export-can``: the recorded CAN frames as an ASC or BLF log.

Every ``lagr_msgs/msg/CanFrame`` channel under ``<ns>/can/`` is written with
python-can's own writers (chosen by the output's suffix), so Vector tools,
``python -m can.player`` and ``can.LogReader`` read it. Frame timestamps are
the recording's log times; the channel is the key's last segment.
"""

from __future__ import annotations

from pathlib import Path

import can

from bag.mcap_io import read_messages
from lagr import messages
from lagr.can_zenoh import FRAME_TYPE, msg_to_frame

SUFFIXES = (".asc", ".blf")


def export_can(source: Path, target: Path) -> int:
    """Write the CAN frames of ``source`` to ``target`` (.asc or .blf); the frame count."""
    if target.suffix.lower() not in SUFFIXES:
        raise ValueError(f"{target}: export-can writes {' or '.join(SUFFIXES)} files")
    count = 0
    writer = can.Logger(str(target))
    try:
        for m in read_messages(source):
            if m.typename != FRAME_TYPE:
                continue
            try:
                msg = messages.decode(m.data, FRAME_TYPE)
            except messages.DecodeError:
                continue
            frame = msg_to_frame(msg, m.key.rsplit("/", 1)[-1])
            frame.timestamp = m.log_time_ns / 1e9
            writer.on_message_received(frame)
            count += 1
    finally:
        writer.stop()
    return count
