"""Low-level host figures: command-to-CAN latency and CPU share at 50 Hz.

Latency: the benchmark publishes ``TwistStamped`` commands on Zenoh whose
turn direction flips every time; the first DRIVE_CMD whose wheel speeds
move toward the new command is the one that carries it, and its stamp
(the host's send time, same machine clock) minus the publish time is the
latency. CPU: the host's share of one core while it runs against the
simulator at real time (50 Hz drive frames and pose, 410 feedback frames a
second, commands at 10 Hz), the feedback frames batched one sample per bus
cycle (the default) and, side by side, one sample per frame
(``--can-frame-samples``); the median of alternating repeats of each.
"""

from __future__ import annotations

import statistics
import threading
import time

import zenoh

from bench.figures import Figure, percentile
from bench.sim import CLK_TCK, _cpu_ticks
from bench.zenoh_floor import subscriber_cpu
from deploy.processes import Child, python_module, router_process
from lagr import can_db, messages
from lagr.can_zenoh import ZenohBus
from lagr.keys import Keys
from lagr.session import open_client, wait_for_subscribers

KEYS = Keys()
TWIST = "geometry_msgs/msg/TwistStamped"


def _twist(v: float, omega: float, t: float) -> bytes:
    msg = messages.default(TWIST, header=messages.header(t, "base_link"))
    msg.twist.linear.x, msg.twist.angular.z = v, omega
    return messages.encode(msg)


def _carrying(frames: list[tuple[float, float]], start: int, direction: float) -> float | None:
    """Stamp of the first frame from ``start`` on whose left wheel moves in ``direction``."""
    for (_, before), (stamp, after) in zip(frames[start - 1:], frames[start:], strict=False):
        if (after - before) * direction > 1e-4:
            return stamp
    return None


def _latency(count: int) -> list[float]:
    with router_process() as endpoint:
        host = Child(python_module("lowlevel", "--connect", endpoint), name="lowlevel")
        session = open_client(endpoint)
        bus = ZenohBus("vehicle", session=session)
        frames: list[tuple[float, float]] = []
        lock = threading.Condition()
        stop = threading.Event()

        def reader():
            while not stop.is_set():
                frame = bus.recv(0.05)
                if frame is not None and frame.arbitration_id == can_db.frame_id("DRIVE_CMD"):
                    with lock:
                        frames.append((frame.timestamp, can_db.decode(frame)[1]["LeftSpeed"]))
                        lock.notify_all()

        thread = threading.Thread(target=reader, daemon=True)
        latencies = []
        try:
            host.wait_for_line("started", 30)
            thread.start()
            pub = session.declare_publisher(KEYS.cmd(), encoding=zenoh.Encoding(messages.encoding_for(TWIST)),
                                            express=True)
            wait_for_subscribers(pub)
            time.sleep(0.3)
            for i in range(count):
                omega = 1.0 if i % 2 else -1.0
                direction = -1.0 if omega > 0 else 1.0  # sign of the left wheel's target
                with lock:
                    start = len(frames)
                sent = time.time()
                pub.put(_twist(0.0, omega, sent))
                with lock:
                    lock.wait_for(lambda s=start, d=direction: _carrying(frames, s, d) is not None, 1.0)
                    carried = _carrying(frames, start, direction)
                if carried is not None:
                    latencies.append((carried - sent) * 1e3)
                time.sleep(0.1)
        finally:
            stop.set()
            thread.join(2)
            bus.shutdown()
            session.close()
            host.stop()
    return latencies


def _cpu_share(wall_s: float, frame_samples: bool = False) -> float:
    with router_process() as endpoint:
        sim = Child(python_module("sim_bridge", "--connect", endpoint, "--no-cameras",
                                  *(["--can-frame-samples"] if frame_samples else [])), name="sim")
        host = Child(python_module("lowlevel", "--connect", endpoint, "--clock", "sim"), name="lowlevel")
        session = open_client(endpoint)
        try:
            sim.wait_for_line("started", 30)
            host.wait_for_line("started", 30)
            pub = session.declare_publisher(KEYS.cmd(), encoding=zenoh.Encoding(messages.encoding_for(TWIST)))
            clock: list[float] = [0.0]
            sub = session.declare_subscriber(KEYS.clock(), lambda s: clock.__setitem__(0, messages.seconds(
                messages.decode_sample(s.payload.to_bytes(), str(s.encoding), "rosgraph_msgs/msg/Clock").clock)))
            time.sleep(1.0)
            ticks0, t0 = _cpu_ticks(host.proc.pid), time.monotonic()
            while time.monotonic() - t0 < wall_s:
                pub.put(_twist(0.4, 0.2, clock[0]))
                time.sleep(0.1)
            ticks1, t1 = _cpu_ticks(host.proc.pid), time.monotonic()
            sub.undeclare()
        finally:
            session.close()
            host.stop()
            sim.stop()
    return (ticks1 - ticks0) / CLK_TCK / (t1 - t0)


def run(quick: bool = False) -> list[Figure]:
    latencies = _latency(60 if quick else 300)
    wall = 3.0 if quick else 10.0
    batched, per_frame = [], []
    for _ in range(1 if quick else 3):  # alternate, so a noisy spell hits both
        batched.append(_cpu_share(wall))
        per_frame.append(_cpu_share(wall, frame_samples=True))
    # the floor: a Python process that only receives the samples the host hears (bench.zenoh_floor)
    floor = subscriber_cpu(250.0, wall)
    return [
        Figure("lowlevel.cmd_to_can_p50_ms", percentile(latencies, 0.5), "ms",
               note=f"Zenoh command -> DRIVE_CMD sent, n={len(latencies)}"),
        Figure("lowlevel.cmd_to_can_p99_ms", percentile(latencies, 0.99), "ms", "<= 2"),
        Figure("lowlevel.cpu_share", statistics.median(batched), "cores", "<= 0.05", peer="a sample per frame",
               peer_value=statistics.median(per_frame),
               note="against the simulator at real time, its feedback frames one Zenoh sample per bus cycle; "
                    "peer: the same with one sample per CAN frame"),
        Figure("lowlevel.zenoh_floor", floor, "cores",
               note="a Python process that only receives 250 Zenoh samples/s, about what the host hears with "
                    "batched frames (100 clock ticks, 50 frame batches, its own 50 drive frames, commands)"),
    ]
