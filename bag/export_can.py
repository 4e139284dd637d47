"""``lagr bag export-can``: the recorded CAN frames as an ASC or BLF log.

Every ``lagr_msgs/msg/CanFrame`` channel under ``<ns>/can/`` is written with
python-can's own writers (chosen by the output's suffix), so Vector tools,
``python -m can.player`` and ``can.LogReader`` read it; the frames of a
``lagr_msgs/msg/CanFrameBatch`` (one bus cycle's frames in one sample) are
written one by one, in order, and ``lagr_msgs/msg/CanFdFrame`` samples as CAN
FD frames. Frame timestamps are the recording's log times (a batch's frames
share its log time); the channel is the key's last segment.
"""

from __future__ import annotations

from pathlib import Path

import can

from bag.mcap_io import read_messages
from lagr.wire import messages
from lagr.wire.can_cdr import BATCH_TYPE, FD_FRAME_TYPE, FRAME_TYPE, decode_fd_frame, msg_to_frame

SUFFIXES = (".asc", ".blf")


def export_can(source: Path, target: Path) -> int:
    """Write the CAN frames of ``source`` to ``target`` (.asc or .blf); the frame count."""
    if target.suffix.lower() not in SUFFIXES:
        raise ValueError(f"{target}: export-can writes {' or '.join(SUFFIXES)} files")
    count = 0
    writer = can.Logger(str(target))
    try:
        for m in read_messages(source):
            if m.typename not in (FRAME_TYPE, BATCH_TYPE, FD_FRAME_TYPE):
                continue
            channel = m.key.rsplit("/", 1)[-1]
            try:
                if m.typename == FD_FRAME_TYPE:
                    frames = [decode_fd_frame(m.data, channel)]
                else:
                    msg = messages.decode(m.data, m.typename)
                    frames = [msg_to_frame(one, channel) for one in (msg.frames if m.typename == BATCH_TYPE else [msg])]
            except messages.DecodeError:
                continue
            for frame in frames:
                frame.timestamp = m.log_time_ns / 1e9
                writer.on_message_received(frame)
                count += 1
    finally:
        writer.stop()
    return count
