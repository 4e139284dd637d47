"""The CAN frames' own CDR codec writes and reads exactly what rosbags does."""

from __future__ import annotations

import can
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lagr.wire import can_cdr, messages
from lagr.wire.can_cdr import BATCH_TYPE, FRAME_TYPE, frame_to_msg, msg_to_frame


@st.composite
def frames(draw) -> can.Message:
    data = draw(st.binary(min_size=0, max_size=8))
    return can.Message(
        timestamp=draw(st.one_of(st.just(1.0), st.floats(min_value=1e-3, max_value=2.1e9))),
        arbitration_id=draw(st.integers(0, 0x1FFFFFFF)),
        is_extended_id=draw(st.booleans()),
        is_remote_frame=draw(st.booleans()),
        is_error_frame=draw(st.booleans()),
        data=data,
        dlc=draw(st.integers(0, 15)) if draw(st.booleans()) else len(data),
        channel=draw(st.one_of(st.none(), st.just(""), st.text(max_size=12), st.just(0))),
        check=False,
    )


def _same(a: can.Message, b: can.Message) -> None:
    assert (a.timestamp, a.arbitration_id, a.is_extended_id, a.is_remote_frame, a.is_error_frame, a.dlc,
            bytes(a.data), a.channel, a.is_rx) == \
           (b.timestamp, b.arbitration_id, b.is_extended_id, b.is_remote_frame, b.is_error_frame, b.dlc,
            bytes(b.data), b.channel, b.is_rx)


@settings(max_examples=300, deadline=None)
@given(st.lists(frames(), max_size=10))
def test_batches_are_byte_for_byte_what_rosbags_writes_and_read_as_rosbags_reads_them(batch):
    by_rosbags = messages.encode(messages.default(BATCH_TYPE, frames=[frame_to_msg(f) for f in batch]))
    assert can_cdr.encode_batch(batch) == by_rosbags
    decoded = can_cdr.decode_frames(by_rosbags, True, "vehicle", is_rx=False)
    expected = [msg_to_frame(m, "vehicle", is_rx=False) for m in messages.decode(by_rosbags, BATCH_TYPE).frames]
    assert len(decoded) == len(expected)
    for ours, theirs in zip(decoded, expected, strict=True):
        _same(ours, theirs)


@settings(max_examples=300, deadline=None)
@given(frames())
def test_single_frames_are_byte_for_byte_what_rosbags_writes_and_read_as_rosbags_reads_them(frame):
    by_rosbags = messages.encode(frame_to_msg(frame))
    assert can_cdr.encode_frame(frame) == by_rosbags
    (ours,) = can_cdr.decode_frames(by_rosbags, False, "can0")
    _same(ours, msg_to_frame(messages.decode(by_rosbags, FRAME_TYPE), "can0"))


def test_a_frame_without_a_stamp_is_stamped_now_as_rosbags_messages_are():
    (frame,) = can_cdr.decode_frames(can_cdr.encode_frame(can.Message(arbitration_id=1, data=b"\1")), False, "x")
    assert frame.timestamp > 1.6e9


def test_big_endian_payloads_are_read_through_rosbags():
    frame = can.Message(timestamp=12.5, arbitration_id=0x204, data=b"\1\2\3", channel="vehicle")
    store = messages.typestore()
    big_endian = bytes(store.serialize_cdr(frame_to_msg(frame), FRAME_TYPE, little_endian=False))
    assert big_endian[:2] == b"\x00\x00"
    (decoded,) = can_cdr.decode_frames(big_endian, False, "vehicle")
    assert (decoded.timestamp, decoded.arbitration_id, bytes(decoded.data)) == (12.5, 0x204, b"\1\2\3")


def _good_batch() -> bytes:
    return can_cdr.encode_batch([can.Message(timestamp=1.0, arbitration_id=i, data=bytes([i] * 8)) for i in range(3)])


@pytest.mark.parametrize("payload, why", [
    (b"", "empty"),
    (b"\x00\x01\x00\x00", "no count"),
    (_good_batch()[:-5], "truncated"),
    (_good_batch() + bytes(8), "beyond the message"),
    (b"\x00\x01\x00\x00" + (1000).to_bytes(4, "little") + bytes(40), "cannot fit"),
    (b"\x00\x01\x00\x00" + (1).to_bytes(4, "little") + bytes(8) + bytes(4) + bytes(16), "no NUL"),
    (b"\x00\x01\x00\x00" + (1).to_bytes(4, "little") + bytes(8) + (10**6).to_bytes(4, "little") + bytes(16),
     "a huge string"),
    (b"\x07\x07garbage", "not CDR"),
])
def test_malformed_batches_raise_decode_error_only(payload, why):
    with pytest.raises(messages.DecodeError):
        can_cdr.decode_frames(payload, True, "vehicle")


def test_malformed_single_frames_raise_decode_error_only():
    good = can_cdr.encode_frame(can.Message(timestamp=1.0, arbitration_id=5, data=b"\5"))
    for payload in (good[:-1], good + bytes(4), good[:10], b"\x00\x01\x00\x00"):
        with pytest.raises(messages.DecodeError):
            can_cdr.decode_frames(payload, False, "vehicle")
