"""The vehicle DBC and the python-can ``zenoh`` interface."""

from __future__ import annotations

import subprocess
import sys
import threading

import can
import pytest

from deploy.processes import Child, python_module
from lagr.vehicle import can_db
from tests.helpers.stopping import interruptible, stopped


@pytest.mark.scenario
def test_cantools_dump_reads_the_dbc():
    result = subprocess.run([sys.executable, "-m", "cantools", "dump", can_db.dbc_path()], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    for name in ("DRIVE_CMD", "WHEEL_SPEEDS", "ENCODERS", "MOTOR_CURRENTS", "VEHICLE_STATUS", "IMU_RATES",
                 "GPS_POSITION"):
        assert name in result.stdout


def test_drive_command_is_50hz_and_feedback_rates():
    assert can_db.cycle_time_s("DRIVE_CMD") == pytest.approx(0.02)
    assert can_db.cycle_time_s("WHEEL_SPEEDS") == pytest.approx(0.02)
    assert can_db.cycle_time_s("GPS_POSITION") == pytest.approx(0.2)


def test_round_trip_through_the_dbc():
    frame = can_db.encode("DRIVE_CMD", {"LeftSpeed": 0.5, "RightSpeed": -0.25, "Enable": 1, "Counter": 3})
    name, signals = can_db.decode(frame)
    assert name == "DRIVE_CMD"
    assert signals["LeftSpeed"] == pytest.approx(0.5) and signals["RightSpeed"] == pytest.approx(-0.25)
    assert signals["Enable"] == 1 and signals["Counter"] == 3


@pytest.mark.parametrize("frame, kind", [
    (can.Message(arbitration_id=0x7FF, data=bytes(8), is_extended_id=False), "unknown_id"),
    (can.Message(arbitration_id=0x100, data=bytes(4), is_extended_id=False), "wrong_dlc"),
    (can.Message(arbitration_id=0x100, data=bytes([1, 0, 0, 0, 1, 0, 0, 0]), is_extended_id=False), "checksum"),
    (can.Message(arbitration_id=0x100, data=bytes([0xFF, 0x7F, 0, 0, 1, 0, 0, (0xFF + 0x7F + 1) & 0xFF]),
                 is_extended_id=False), "out_of_range"),
])
def test_malformed_frames_are_classified(frame, kind):
    with pytest.raises(can_db.CanFrameError) as info:
        can_db.decode(frame)
    assert info.value.kind == kind


def test_rolling_counter_rejects_a_skip_and_a_stray_frame_and_picks_the_stream_up_again():
    counter = can_db.RollingCounter()
    assert counter.check("X", 14) and counter.check("X", 15) and counter.check("X", 0)  # wraps at 16
    assert not counter.check("X", 2)  # 1 was lost
    assert counter.check("X", 3) and counter.check("X", 4)  # one frame after the loss, the stream is back
    assert not counter.check("X", 11)  # a stray frame
    assert counter.check("X", 5), "the stream goes on past a stray frame"
    assert not counter.check("X", 5), "a repeated frame does not follow"
    assert counter.check("Y", 7), "each message has its own stream"
    counter.reset()
    assert counter.check("X", 9)


def _send_from_another_process(router: str, *sends: str) -> None:
    """Run ``sends`` (statements using ``bus`` and ``can``) in a real second process on the router."""
    sender = subprocess.run([sys.executable, "-c", "\n".join((
        "import can, time",
        f"bus = can.Bus(interface='zenoh', channel='vehicle', connect='{router}')",
        "time.sleep(0.5)",
        *sends,
        "time.sleep(0.3)",
        "bus.shutdown()"))], capture_output=True, text=True, timeout=60)
    assert sender.returncode == 0, sender.stderr


@pytest.mark.scenario
@pytest.mark.parametrize("polled", [False, True], ids=["queued", "polled"])
def test_zenoh_bus_between_processes_with_filters_and_own_messages(router, polled):
    a = can.Bus(interface="zenoh", channel="vehicle", connect=router, polled=polled)
    b = can.Bus(interface="zenoh", channel="vehicle", connect=router, receive_own_messages=True, polled=polled,
                can_filters=[{"can_id": 0x100, "can_mask": 0x7FF}])
    try:
        _send_from_another_process(router,
                                   "bus.send(can.Message(arbitration_id=0x200, data=[9], is_extended_id=False))",
                                   "bus.send(can.Message(arbitration_id=0x100, data=[1, 2, 3], is_extended_id=False))")
        got = b.recv(5.0)
        assert got is not None and got.arbitration_id == 0x100 and bytes(got.data) == b"\x01\x02\x03"
        assert got.is_rx
        assert b.recv(0.3) is None, "the filter drops 0x200"
        b.send(can.Message(arbitration_id=0x100, data=[7], is_extended_id=False))
        own = b.recv(2.0)
        assert own is not None and not own.is_rx, "own messages come back marked as sent"
        from_b = [a.recv(2.0) for _ in range(3)]
        assert [m.arbitration_id for m in from_b if m] == [0x200, 0x100, 0x100]
        assert a.recv(0.3) is None, "a does not receive its own frames"
    finally:
        a.shutdown()
        b.shutdown()


@pytest.mark.scenario
@pytest.mark.parametrize("polled", [False, True], ids=["queued", "polled"])
def test_a_batch_of_frames_arrives_frame_by_frame_in_order_and_a_bad_batch_is_counted(router, polled):
    import zenoh

    from lagr.hosting.session import open_client
    from lagr.wire import messages
    from lagr.wire.can_cdr import BATCH_TYPE, frame_to_msg
    from lagr.wire.keys import Keys

    b = can.Bus(interface="zenoh", channel="vehicle", connect=router, polled=polled,
                can_filters=[{"can_id": 0x200, "can_mask": 0x700}])
    garbage = open_client(router)
    try:
        _send_from_another_process(router, "bus.send_batch([can.Message(arbitration_id=i, data=[i & 0xFF], "
                                   "is_extended_id=False, timestamp=50.0 + i) for i in (0x201, 0x202, 0x300, 0x203)])")
        got = [b.recv(2.0) for _ in range(3)]
        assert [(m.arbitration_id, bytes(m.data), m.timestamp) for m in got if m] == \
            [(0x201, b"\x01", 50.0 + 0x201), (0x202, b"\x02", 50.0 + 0x202), (0x203, b"\x03", 50.0 + 0x203)]
        assert b.recv(0.3) is None, "the filter drops 0x300 from the batch"
        # a batch that does not decode is counted; the bus goes on with what follows it
        batch_encoding = zenoh.Encoding(messages.encoding_for(BATCH_TYPE))
        pub = garbage.declare_publisher(Keys().can("vehicle"), encoding=batch_encoding)
        pub.put(b"\x00\x01\x00\x00\xff\xff\xff\x7f")  # CDR header, then 2**31 - 1 frames that are not there
        good = messages.default(BATCH_TYPE, frames=[frame_to_msg(can.Message(arbitration_id=0x204, data=[4],
                                                                                is_extended_id=False))])
        pub.put(messages.encode(good))  # same publisher: it arrives after the garbage
        after = b.recv(5.0)
        assert after is not None and after.arbitration_id == 0x204
        assert b.malformed == 1
        pub.undeclare()
    finally:
        garbage.close()
        b.shutdown()


@pytest.mark.scenario
@pytest.mark.parametrize("polled", [False, True], ids=["queued", "polled"])
def test_drain_takes_every_frame_received_so_far_in_order(router, polled):
    from lagr.vehicle.can_zenoh import ZenohBus

    reader = ZenohBus("vehicle", connect=router, polled=polled, can_filters=[{"can_id": 0x200, "can_mask": 0x700}])
    try:
        assert reader.drain() == []
        _send_from_another_process(router, "bus.send_batch([can.Message(arbitration_id=i, data=[i & 0xFF], "
                                   "is_extended_id=False) for i in (0x201, 0x300, 0x202)])",
                                   "bus.send(can.Message(arbitration_id=0x203, data=[3], is_extended_id=False))")
        taken, drains = [reader.recv(5.0)], []
        while taken[-1] is not None and taken[-1].arbitration_id != 0x203 and len(taken) < 4:
            drains.append(reader.drain())  # what has come so far; recv waits for the rest, if it is still on its way
            taken += drains[-1] or [reader.recv(5.0)]
        assert [frame.arbitration_id for frame in taken if frame] == [0x201, 0x202, 0x203], "in order, 0x300 filtered"
        assert all(frame.is_rx for frame in taken)
        if polled:  # recv took one frame of the batch's sample; the rest of it waits for drain
            assert drains[0] and drains[0][0].arbitration_id == 0x202
        assert reader.drain() == [] and reader.recv(0) is None
    finally:
        reader.shutdown()


def test_a_polled_bus_takes_no_listener_and_its_options_parse_as_flags(router):
    from lagr.vehicle.can_zenoh import ZenohBus

    bus = ZenohBus("vehicle", connect=router, polled="true", receive_own_messages="0")
    try:
        assert bus.polled and not bus.receive_own_messages, "config files give strings"
        with pytest.raises(can.CanOperationError, match="polled"):
            bus.add_listener(print)
    finally:
        bus.shutdown()
    assert bus.drain() == [] and bus.recv(0) is None, "a shut-down bus has nothing, and does not fail"
    with pytest.raises(can.CanInitializationError, match="polled='sometimes'"):
        ZenohBus("vehicle", connect=router, polled="sometimes")


@pytest.mark.scenario
def test_python_can_logger_and_player_work_on_the_zenoh_bus(router, tmp_path):
    trace = tmp_path / "trace.asc"
    logger = Child([*interruptible("can.logger"), "-i", "zenoh", "-c", "vehicle", "--bus-kwargs", f"connect={router}",
                    "-f", str(trace)], name="can.logger")
    try:
        logger.wait_for_line("Connected to ZenohBus", 30)
        sim = subprocess.run(python_module("sim_bridge", "--connect", router, "--no-cameras", "--duration", "2",
                                           "--rtf", "2"), capture_output=True, text=True, timeout=60)
        assert sim.returncode == 0, sim.stderr
    finally:
        logger.proc.send_signal(2)
        stopped(logger)
    text = trace.read_text()
    assert " 201 " in text and " 300 " in text, "wheel speed and IMU frames appear in the trace"
    # the recorded trace plays back onto the bus and a listener decodes it
    listener = can.Bus(interface="zenoh", channel="vehicle", connect=router)
    decoded: list[str] = []
    done = threading.Event()

    def listen():
        while not done.is_set():
            frame = listener.recv(0.2)
            if frame is not None:
                decoded.append(can_db.decode(frame)[0])

    thread = threading.Thread(target=listen)
    thread.start()
    try:
        player = subprocess.run([sys.executable, "-m", "can.player", "-i", "zenoh", "-c", "vehicle", "--bus-kwargs",
                                 f"connect={router}", "--ignore-timestamps", str(trace)], capture_output=True,
                                text=True, timeout=60)
        assert player.returncode == 0, player.stderr
    finally:
        done.set()
        thread.join(5)
        listener.shutdown()
    assert "WHEEL_SPEEDS" in decoded and "IMU_RATES" in decoded


def test_a_frame_sent_right_after_two_buses_open_is_never_lost(router):
    """As on a wire: a bus that can.Bus() returned hears every frame sent after (lagr.vehicle.can_members)."""
    lost = 0
    for i in range(20):
        channel = f"join-{i}"
        with can.Bus(interface="zenoh", channel=channel, connect=router) as one, \
                can.Bus(interface="zenoh", channel=channel, connect=router) as two:
            one.send(can.Message(arbitration_id=0x100 + i, data=[i], is_extended_id=False))
            two.send(can.Message(arbitration_id=0x200 + i, data=[i], is_extended_id=False))
            lost += two.recv(1.0) is None
            lost += one.recv(1.0) is None
    assert lost == 0


def test_can_fd_frames_travel_whole_and_a_length_fd_has_not_is_refused(router):
    with can.Bus(interface="zenoh", channel="fd", connect=router) as one, \
            can.Bus(interface="zenoh", channel="fd", connect=router) as two:
        sent = can.Message(arbitration_id=0x18DA00F1, is_extended_id=True, is_fd=True, bitrate_switch=True,
                           error_state_indicator=True, data=bytes(range(64)))
        one.send_batch([can.Message(arbitration_id=0x10, data=[1], is_extended_id=False), sent])
        first, second = two.recv(1.0), two.recv(1.0)
        assert first.arbitration_id == 0x10 and not first.is_fd
        assert second.is_fd and second.bitrate_switch and second.error_state_indicator and second.is_extended_id
        assert bytes(second.data) == bytes(range(64)) and second.dlc == 64
        with pytest.raises(can.CanOperationError, match="carries one of"):
            one.send(can.Message(arbitration_id=0x11, is_fd=True, data=bytes(10), check=False))
        with pytest.raises(can.CanOperationError, match="at most 8 data bytes"):
            one.send(can.Message(arbitration_id=0x12, data=bytes(12), check=False))
