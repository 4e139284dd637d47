"""Recording and replaying real traffic: the simulator and the low-level host
over a real router, recorded by ``lagr record``, read back by independent
readers (``mcap`` + ``mcap-ros2-support``, ``rosbags``), repaired, exported,
and replayed onto Zenoh."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import threading
import time
from pathlib import Path

import can
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from bag.info import bag_info
from bag.mcap_io import read_messages, stream_messages
from deploy.processes import Child, python_module
from lagr.wire import messages
from lagr.wire.keys import Keys
from tests.helpers.status import status_values

KEYS = Keys()
SIM_SECONDS = 4.0


def record_traffic(router: str, out: Path, *extra: str) -> Child:
    """A short run of the simulator (small cameras) and the low-level host, recorded; returns the recorder."""
    recorder = Child(python_module("bag.record", "-o", str(out), "--connect", router, "--clock", "sim", *extra),
                     name="recorder")
    recorder.wait_for_line("recording", 20)
    lowlevel = Child(python_module("lowlevel", "--connect", router, "--clock", "sim", "--datum", "33.7756,-84.3963",
                                   "--initial-pose", "0,0,0"), name="lowlevel")
    lowlevel.wait_for_line("started", 20)
    sim = Child(python_module("sim_bridge", "--connect", router, "--world", "open_field", "--camera-size", "64x48",
                              "--duration", str(SIM_SECONDS)), name="sim")
    try:
        assert sim.proc.wait(timeout=60) == 0, sim.text()
    finally:
        sim.stop()
        lowlevel.stop()
    return recorder


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    from deploy.processes import router_process

    out = tmp_path_factory.mktemp("rec") / "run.mcap"
    with router_process() as router:
        recorder = record_traffic(router, out)
        recorder.signal(signal.SIGINT)  # Ctrl-C: summary and index
        assert recorder.proc.wait(timeout=20) == 0, recorder.text()
    return out


@pytest.mark.scenario
def test_recording_is_ros2_mcap_with_one_channel_per_key_and_full_schemas(recording):
    with open(recording, "rb") as f:
        reader = make_reader(f)
        header, summary = reader.get_header(), reader.get_summary()
    assert header.profile == "ros2"
    assert summary is not None and summary.chunk_indexes, "Ctrl-C left a summary and an index"
    topics = {c.topic: c for c in summary.channels.values()}
    for key in (KEYS.clock(), KEYS.can("vehicle"), KEYS.odom(), KEYS.stereo("left"), KEYS.truth("state")):
        channel = topics["/" + key]
        assert channel.message_encoding == "cdr" and channel.metadata["zenoh_key"] == key
    for schema in summary.schemas.values():
        assert schema.encoding == "ros2msg"
    odom = next(s for s in summary.schemas.values() if s.name == "nav_msgs/msg/Odometry")
    assert b"MSG: std_msgs/Header" in odom.data, "dependencies are concatenated into the definition"
    assert any(c.compression == "zstd" for c in summary.chunk_indexes)


@pytest.mark.scenario
def test_every_channel_decodes_with_mcap_ros2_support(recording):
    counts: dict[str, int] = {}
    with open(recording, "rb") as f:
        for _, channel, _, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            assert decoded is not None
    assert counts["/" + KEYS.clock()] >= SIM_SECONDS * 100 * 0.99, "sim time as the log time, every tick"
    assert counts["/" + KEYS.stereo("left")] >= SIM_SECONDS * 4 - 1


@pytest.mark.scenario
def test_every_channel_decodes_with_rosbags(recording):
    from rosbags.highlevel import AnyReader

    seen = set()
    with AnyReader([recording]) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            seen.add(connection.topic)
        assert seen == {c.topic for c in reader.connections}
    truth = [m for m in read_messages(recording) if m.key == KEYS.truth("state")]
    last = messages.decode(truth[-1].data, "lagr_msgs/msg/SimTruth")
    assert abs(truth[-1].log_time_ns / 1e9 - messages.seconds(last.header.stamp)) < 0.05, "log time is sim time"


@pytest.mark.scenario
def test_bag_info_lists_keys_types_counts_rates_and_duration(recording):
    result = subprocess.run(["lagr", "bag", "info", str(recording)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert "rosgraph_msgs/msg/Clock" in result.stdout and KEYS.clock() in result.stdout
    info = bag_info(recording)
    assert info.indexed and abs(info.duration_s - SIM_SECONDS) < 0.5
    clock = info.keys[KEYS.clock()]
    assert 95 <= clock.rate_hz <= 105


@pytest.mark.scenario
@pytest.mark.parametrize("suffix", [".asc", ".blf"])
def test_export_can_writes_frames_python_can_reads_back(recording, tmp_path, suffix):
    out = tmp_path / f"can{suffix}"
    result = subprocess.run(["lagr", "bag", "export-can", str(recording), str(out)], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr
    frames = list(can.LogReader(str(out)))
    # the frames in the recording, counted with the independent reader: single ones and batches
    recorded, batches = 0, 0
    with open(recording, "rb") as f:
        for _, channel, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            if channel.topic == "/" + KEYS.can("vehicle"):
                batched = getattr(msg, "frames", None)
                recorded += 1 if batched is None else len(batched)
                batches += batched is not None
    assert len(frames) == recorded > 100
    assert batches > 0, "the simulator's feedback frames came in batches"
    # drive commands from the low-level host and the simulator's batched feedback are both in it
    assert {f.arbitration_id for f in frames} >= {0x100, 0x201, 0x300}


@pytest.mark.scenario
@pytest.mark.timeout(120)
def test_data_reaches_the_file_every_second_and_a_killed_recording_is_recovered(router, tmp_path):
    out = tmp_path / "killed.mcap"
    recorder = Child(python_module("bag.record", "-o", str(out), "--connect", router), name="recorder")
    recorder.wait_for_line("recording", 20)
    sim = Child(python_module("sim_bridge", "--connect", router, "--no-cameras"), name="sim")
    try:
        sim.wait_for_line("started", 20)
        time.sleep(3.0)  # let it record; there is no event for "some seconds of traffic happened"
        on_disk = list(stream_messages(out))
        lag = time.time() - on_disk[-1].log_time_ns / 1e9
        assert lag < 2.0, f"the newest message on disk is {lag:.1f} s old while recording"
        recorder.signal(signal.SIGKILL)
        recorder.proc.wait(timeout=10)
    finally:
        sim.stop()
        recorder.stop()
    report: dict = {}
    survived = list(stream_messages(out, report=report))
    assert len(survived) >= len(on_disk)
    fixed = tmp_path / "fixed.mcap"
    result = subprocess.run(["lagr", "bag", "recover", str(out), str(fixed)], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    with open(fixed, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.message_count == len(survived)


@pytest.mark.scenario
def test_bag_commands_fail_clearly_on_bad_files(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    result = subprocess.run(["lagr", "bag", "info", str(junk)], capture_output=True, text=True, timeout=60)
    assert result.returncode != 0 and "junk.mcap" in result.stderr and "Traceback" not in result.stderr
    missing = subprocess.run(["lagr", "bag", "info", str(tmp_path / "nope.mcap")], capture_output=True, text=True,
                             timeout=60)
    assert missing.returncode == 2 and "no such file" in missing.stderr
    bad_out = subprocess.run(["lagr", "record", "-o", str(tmp_path / "x.txt")], capture_output=True, text=True,
                             timeout=60)
    assert bad_out.returncode == 2 and ".mcap" in bad_out.stderr


@pytest.mark.scenario
@pytest.mark.timeout(120)
def test_replay_publishes_with_original_timing_and_hosts_follow_its_clock(recording, router, client):
    session = client()
    got: list[tuple[str, float]] = []
    lock = threading.Lock()

    def on_sample(sample) -> None:
        with lock:
            got.append((str(sample.key_expr), time.monotonic()))

    sub = session.declare_subscriber(KEYS.everything(), on_sample)
    statuses: list[dict] = []
    status_sub = session.declare_subscriber(KEYS.status("planner"), lambda s: statuses.append(status_values(s)))
    # A host on sim time, following the replayed clock.
    planner = Child(python_module("planner_host", "--connect", router, "--clock", "sim", "--goal", "25,0",
                                  "--map-size", "60", "--fresh-map", "--map-file", str(recording.parent / "m.npz")),
                    name="planner")
    planner.wait_for_line("started", 60)
    replay = Child(python_module("bag.replay", str(recording), "--connect", router, "--rate", "2",
                                 "--exclude", KEYS.can_all()), name="replay")
    try:
        assert replay.proc.wait(timeout=60) == 0, replay.text()
        time.sleep(1.2)  # one more status period of the planner
    finally:
        replay.stop()
        planner.stop()
        sub.undeclare()
        status_sub.undeclare()
    keys = {k for k, _ in got}
    assert KEYS.can("vehicle") not in keys, "--exclude left the CAN frames out"
    clock_times = [t for k, t in got if k == KEYS.clock()]
    recorded_clock = [m for m in read_messages(recording) if m.key == KEYS.clock()]
    assert len(clock_times) == len(recorded_clock)
    span = clock_times[-1] - clock_times[0]
    expected = (recorded_clock[-1].log_time_ns - recorded_clock[0].log_time_ns) / 1e9 / 2
    assert abs(span - expected) < 0.15 * expected, f"replayed in {span:.2f} s, recorded {expected:.2f} s at rate 2"
    planner_time = max(float(s["time_s"]) for s in statuses)
    assert planner_time >= SIM_SECONDS - 0.5, "the planner's clock followed the recording"


@pytest.mark.skipif(shutil.which("mcap") is None and not (Path.home() / "go" / "bin" / "mcap").exists(),
                    reason="the Go mcap CLI is not installed (go install github.com/foxglove/mcap/go/cli/mcap@latest)")
def test_mcap_doctor_reports_no_error(recording):
    tool = shutil.which("mcap") or str(Path.home() / "go" / "bin" / "mcap")
    result = subprocess.run([tool, "doctor", str(recording)], capture_output=True, text=True, timeout=120,
                            env={**os.environ, "NO_COLOR": "1"})
    assert result.returncode == 0, result.stdout + result.stderr
    assert "error" not in (result.stdout + result.stderr).lower()


@pytest.mark.scenario
def test_lagr_up_record_option_is_documented():
    result = subprocess.run(["lagr", "up", "--help"], capture_output=True, text=True, timeout=60)
    assert "--record" in result.stdout


@pytest.mark.scenario
@pytest.mark.timeout(600)
def test_a_fresh_planner_against_a_recording_plans_and_votes_like_the_recorded_one(tmp_path):
    from deploy.processes import router_process
    from tests.test_planner_process import WORLD

    world = tmp_path / "detour.yaml"
    world.write_text(WORLD)
    recorded = tmp_path / "mission.mcap"
    run = subprocess.run(["lagr", "up", "--world", str(world), "--router", "auto", "--out", str(tmp_path / "run"),
                          "--record", str(recorded), "--timeout", "60", "--quiet"],
                         capture_output=True, text=True, timeout=400)
    assert run.returncode == 0, run.stdout[-3000:]
    rerun = tmp_path / "rerun.mcap"
    with router_process() as router:
        recorder = Child(python_module("bag.record", "-o", str(rerun), "--connect", router, "--clock", "sim",
                                       "--keys", KEYS.path(), "--keys", KEYS.votes()), name="recorder")
        recorder.wait_for_line("recording", 20)
        planner = Child(python_module("planner_host", "--connect", router, "--clock", "sim", "--goal", "9,0",
                                      "--map-size", "60", "--fresh-map", "--map-file", str(tmp_path / "m.npz")),
                        name="planner")
        planner.wait_for_line("started", 60)
        replay = Child(python_module("bag.replay", str(recorded), "--connect", router,
                                     "--exclude", f"{KEYS.ns}/planner/**", "--exclude", f"{KEYS.ns}/lockstep/**"),
                       name="replay")
        try:
            assert replay.proc.wait(timeout=300) == 0, replay.text()
        finally:
            replay.stop()
            planner.stop()
            recorder.signal(signal.SIGINT)
            recorder.proc.wait(timeout=20)
    from tests.helpers.replay_compare import compare_paths, compare_votes

    paths = compare_paths(recorded, rerun)
    votes = compare_votes(recorded, rerun)
    # Tolerances: the fresh planner runs free against recorded timing, not in lock-step, so
    # its cycles fall up to one period (0.1 s) away from the recorded ones.
    assert paths.matched >= 20, paths
    assert paths.median_m <= 0.25, paths
    assert votes.matched >= 100, votes
    assert votes.agree_fraction >= 0.8, votes


@pytest.mark.scenario
def test_recording_passes_the_checks_mcap_doctor_makes(recording):
    """What `mcap doctor` checks, with the mcap package (the Go tool cannot be installed here):
    every CRC, the statistics against the messages, each chunk's time range against its messages."""
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader

    with open(recording, "rb") as f:
        records = list(StreamReader(f, validate_crcs=True, emit_chunks=True).records)
    chunks = [r for r in records if isinstance(r, Chunk)]
    assert chunks
    with open(recording, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        counted: dict[int, int] = {}
        for _, channel, _message in reader.iter_messages():
            counted[channel.id] = counted.get(channel.id, 0) + 1
    assert counted == dict(summary.statistics.channel_message_counts)
    for index in summary.chunk_indexes:
        with open(recording, "rb") as f:
            f.seek(index.chunk_start_offset)
            chunk = next(r for r in StreamReader(f, skip_magic=True, emit_chunks=False).records
                         if isinstance(r, Message))
        assert index.message_start_time <= chunk.log_time <= index.message_end_time


@pytest.mark.scenario
@pytest.mark.timeout(120)
def test_a_looping_replay_jumps_the_clock_back_and_hosts_reset_and_carry_on(recording, router, client):
    session = client()
    statuses: list[dict] = []
    commands: list[float] = []
    subs = [session.declare_subscriber(KEYS.status("planner"), lambda s: statuses.append(status_values(s))),
            session.declare_subscriber(KEYS.cmd(), lambda s: commands.append(time.monotonic()))]
    planner = Child(python_module("planner_host", "--connect", router, "--clock", "sim", "--goal", "25,0",
                                  "--map-size", "60", "--fresh-map", "--map-file", str(recording.parent / "loop.npz")),
                    name="planner")
    planner.wait_for_line("started", 60)
    replay = Child(python_module("bag.replay", str(recording), "--connect", router, "--rate", "2", "--loop",
                                 "--exclude", KEYS.can_all()), name="replay")
    try:
        replay.wait_for_line("started", 30)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not any(s.get("clock_epoch", 0) >= 2 for s in statuses):
            time.sleep(0.2)  # status arrives once a second; there is no event for "two jumps happened"
        jumped_at = time.monotonic()
        time.sleep(1.5)
    finally:
        replay.stop()
        planner.stop()
        for sub in subs:
            sub.undeclare()
    assert any(s.get("clock_epoch", 0) >= 2 for s in statuses), "the planner saw the clock jump back twice"
    assert "jumped back" in planner.text()
    assert any(t > jumped_at for t in commands), "and kept commanding after it"
    assert planner.proc.returncode == 0
