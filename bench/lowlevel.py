"""Low-level host figures: command-to-CAN latency and CPU share at 50 Hz.

Latency: the benchmark publishes ``TwistStamped`` commands on Zenoh whose
turn direction flips every time; the first DRIVE_CMD whose wheel speeds
move toward the new command is the one that carries it, and its stamp
(the host's send time, same machine clock) minus the publish time is the
latency, from the fourth command on. It is measured with the host and the
router as the shipped systemd units run them — at a real-time priority
(``--rt-priority``) and holding the machine's idle cores within 0 µs of waking
(``--cpu-latency-us 0``, where this process may) — and, side by side in
alternating repeats, at the default scheduling with no latency request; then
both again with every core kept busy. Each latency figure's note quotes the
hypervisor's share of CPU time during its runs (``machine.steal_share``): on
a virtual machine whose idle cores halt, the outliers come while it takes the
cores, and the latency request is what keeps them from halting (Session 24).
CPU: the host's share of one core while it runs against the simulator at real time
(50 Hz drive frames and pose, 410 feedback frames a second, commands at
10 Hz), the feedback frames batched one sample per bus cycle (the default)
and, side by side, one sample per frame (``--can-frame-samples``), and on the
system clock as on a robot (no clock samples to follow); the median of
alternating repeats of each.

Why the share is what it is: ``lowlevel.bus_cycle_us`` runs one bus cycle's
frames through the host's core in this process, idle 20 ms before each cycle
as at 50 Hz, and side by side the same cycles back to back. On this machine
the same work costs several times more CPU after 20 ms idle (cold caches, a
woken CPU) than warm: the host's share is set by how much code each of its
wake-ups runs (about 210 a second: 160 samples heard, 50 ticks), more than by
what that code computes.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import can
import zenoh

from bench.figures import Figure, percentile
from bench.machine import StealTally
from bench.zenoh_floor import subscriber_cpu
from deploy.processes import Child, cpu_seconds, python_module, router_process, thread_cpu_seconds, thread_wakeups
from lagr import can_db, cpu_latency, messages, realtime
from lagr.can_zenoh import ZenohBus
from lagr.keys import Keys
from lagr.session import open_client, wait_for_subscribers

KEYS = Keys()
TWIST = "geometry_msgs/msg/TwistStamped"
RT_PRIORITY = "50"  # the systemd units' (deploy/systemd)
CPU_LATENCY_US = "0"  # theirs too
# Not counted: start-up, not the steady state. The first command after the host started took 7-43 ms
# while rosbags built its type's codec (now built at setup, messages.prepare); it still sometimes
# takes several (7.5 ms in one of four runs), which would be one of every run's worst few.
WARM_UP = 3
COMMAND_SOURCE_PRIORITY = 60
# What the host hears on the sim clock (bench.zenoh_floor); 250 until Session 16, which counted the
# host's own drive frames, no longer sent back to it.
FLOOR_SAMPLES_PER_S = 160.0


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


@contextmanager
def _cores_busy(busy: bool) -> Iterator[None]:
    """Every core kept busy by a spinning process at the ordinary priority, while the block runs."""
    spinners = ([subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(os.cpu_count() or 1)]
                if busy else [])
    try:
        yield
    finally:
        for spinner in spinners:
            spinner.kill()
            spinner.wait()


def units_scheduling() -> list[str]:
    """The host's and router's options as the systemd units run them, as far as this process may."""
    return ["--rt-priority", RT_PRIORITY, *(["--cpu-latency-us", CPU_LATENCY_US] if cpu_latency.permitted() else [])]


def _latency(count: int, rt: bool = False, busy: bool = False) -> list[float]:
    """Command-to-frame latencies (ms); ``rt``: host and router as the systemd units run them
    (:func:`units_scheduling`); ``busy``: every core busy meanwhile, and this process, the command
    source (the planner, on a computer of its own on a robot), at a real-time priority above
    theirs, so what is measured is the host's own wait."""
    scheduling = units_scheduling() if rt else []
    with router_process(args=scheduling) as endpoint, _cores_busy(busy):
        host = Child(python_module("lowlevel", "--connect", endpoint, *scheduling), name="lowlevel")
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
            if busy:
                realtime.set_priority(COMMAND_SOURCE_PRIORITY)  # this process's threads, Zenoh's too
            time.sleep(0.3)
            for i in range(-WARM_UP, count):
                omega = 1.0 if i % 2 else -1.0
                direction = -1.0 if omega > 0 else 1.0  # sign of the left wheel's target
                with lock:
                    start = len(frames)
                sent = time.time()
                pub.put(_twist(0.0, omega, sent))
                with lock:
                    lock.wait_for(lambda s=start, d=direction: _carrying(frames, s, d) is not None, 1.0)
                    carried = _carrying(frames, start, direction)
                if carried is not None and i >= 0:
                    latencies.append((carried - sent) * 1e3)
                time.sleep(0.1)
        finally:
            if busy:
                realtime.reset()
            stop.set()
            thread.join(2)
            bus.shutdown()
            session.close()
            host.stop()
    return latencies


def _cpu_share(wall_s: float, frame_samples: bool = False, clock: str = "sim",
               keep_frames: list | None = None, host_module: tuple[str, ...] = ("lowlevel",),
               threads: dict[str, float] | None = None, wakeups: dict[str, float] | None = None) -> float:
    """The host's CPU against the simulator at real time, on the simulator's clock or (``clock="wall"``,
    as on a robot, where nothing publishes a clock) the system clock; ``keep_frames`` collects a few
    seconds of the vehicle's frames; ``host_module``: the module that runs the host and its first
    arguments (``bench.lowlevel_parts`` runs an instrumented one); ``threads`` gets each of the host's
    threads' share of a core over the same time, by thread name, and ``wakeups`` how often a second each
    was woken."""
    with router_process() as endpoint:
        sim = Child(python_module("sim_bridge", "--connect", endpoint, "--no-cameras",
                                  *(["--can-frame-samples"] if frame_samples else [])), name="sim")
        host = Child(python_module(*host_module, "--connect", endpoint, "--clock", clock), name="lowlevel")
        session = open_client(endpoint)
        bus = None
        try:
            sim.wait_for_line("started", 30)
            host.wait_for_line("started", 30)
            pub = session.declare_publisher(KEYS.cmd(), encoding=zenoh.Encoding(messages.encoding_for(TWIST)))
            sim_time = [0.0]
            sub = session.declare_subscriber(KEYS.clock(), lambda s: sim_time.__setitem__(0, messages.seconds(
                messages.decode_sample(s.payload.to_bytes(), str(s.encoding), "rosgraph_msgs/msg/Clock").clock)))
            if keep_frames is not None:
                bus = ZenohBus("vehicle", session=session)
                bus.add_listener(lambda f: len(keep_frames) < 2000 and keep_frames.append(f))
            time.sleep(1.0)
            threads0 = thread_cpu_seconds(host.proc.pid) if threads is not None else {}
            wakeups0 = thread_wakeups(host.proc.pid) if wakeups is not None else {}
            cpu0, t0 = cpu_seconds(host.proc.pid), time.monotonic()
            while time.monotonic() - t0 < wall_s:
                # stamped in the host's clock, or its freshness check drops them
                pub.put(_twist(0.4, 0.2, sim_time[0] if clock == "sim" else time.time()))
                time.sleep(0.1)
            cpu1, t1 = cpu_seconds(host.proc.pid), time.monotonic()
            if threads is not None:
                for (tid, name), seconds in thread_cpu_seconds(host.proc.pid).items():
                    share = (seconds - threads0.get((tid, name), 0.0)) / (t1 - t0)
                    threads[name] = threads.get(name, 0.0) + share
            if wakeups is not None:
                for (tid, name), count in thread_wakeups(host.proc.pid).items():
                    wakeups[name] = wakeups.get(name, 0.0) + (count - wakeups0.get((tid, name), 0)) / (t1 - t0)
            sub.undeclare()
        finally:
            if bus is not None:
                bus.shutdown()
            session.close()
            host.stop()
            sim.stop()
    return (cpu1 - cpu0) / (t1 - t0)


def _bus_cycle_us(frames: list, gap_s: float) -> float:
    """Median thread CPU (µs) of the host's work on one bus cycle of ``frames`` (the vehicle's 8 frames of
    a 20 ms cycle, decoded and handled by the host's core, its IMU republished as a message), with
    ``gap_s`` of idle before each cycle, in this process."""
    from lowlevel.core import LowLevelCore, Outputs

    def imu(*_):
        messages.encode(messages.default("sensor_msgs/msg/Imu"))

    bus = can.Bus(interface="virtual", channel="bench-cycle")
    try:
        core = LowLevelCore(bus, lambda: frames[-1].timestamp, Outputs(imu=imu), initial_pose=(0.0, 0.0, 0.0))
        costs = []
        for start in range(0, len(frames) - 8, 8):
            if gap_s:
                time.sleep(gap_s)
            t0 = time.thread_time_ns()
            for frame in frames[start:start + 8]:
                core.on_frame(frame)
            costs.append((time.thread_time_ns() - t0) / 1e3)
    finally:
        bus.shutdown()
    return statistics.median(costs)


def _over_2_ms(latencies: list[float]) -> int:
    return sum(ms > 2.0 for ms in latencies)


def _note(*parts: str) -> str:
    """A figure's note from its parts, the empty ones left out."""
    return "; ".join(part for part in parts if part)


def run(quick: bool = False) -> list[Figure]:
    rt = realtime.permitted()
    latencies, default_latencies, busy_latencies, busy_default = [], [], [], []
    steal = StealTally()  # the latency outliers come when the hypervisor takes the cores (Session 24)
    count = 60 if quick else 150
    for _ in range(1 if quick else 2):  # alternate, so a noisy spell hits both
        if rt:
            with steal.measure("as the units"):
                latencies += _latency(count, rt=True)
            with steal.measure("busy, as the units"):
                busy_latencies += _latency(count, rt=True, busy=True)
            with steal.measure("busy, default"):
                busy_default += _latency(count, busy=True)
        with steal.measure("default"):
            default_latencies += _latency(count)
    if not rt:
        latencies = default_latencies
    wall = 3.0 if quick else 10.0
    batched, per_frame, system_clock, frames = [], [], [], []
    for _ in range(1 if quick else 3):  # alternate, so a noisy spell hits all
        with steal.measure("sim clock"):
            batched.append(_cpu_share(wall, keep_frames=frames if not frames else None))
        per_frame.append(_cpu_share(wall, frame_samples=True))
        system_clock.append(_cpu_share(wall, clock="wall"))
    # the floor: a Python process that only receives the samples the host hears (bench.zenoh_floor)
    floor = subscriber_cpu(FLOOR_SAMPLES_PER_S, wall)
    scheduling = (f"host and router as the systemd units run them: {' '.join(units_scheduling())}" if rt else
                  "default scheduling: this process may not ask for a real-time priority")
    return [
        Figure("lowlevel.cmd_to_can_p50_ms", percentile(latencies, 0.5), "ms",
               peer="default scheduling" if rt else "", peer_value=percentile(default_latencies, 0.5) if rt else None,
               note=f"Zenoh command -> DRIVE_CMD sent, n={len(latencies)}; {scheduling}"),
        Figure("lowlevel.cmd_to_can_p99_ms", percentile(latencies, 0.99), "ms", "<= 2",
               peer="default scheduling" if rt else "",
               peer_value=percentile(default_latencies, 0.99) if rt else None,
               note=_note(f"{_over_2_ms(latencies)} of {len(latencies)} over 2 ms"
                          + (f" ({_over_2_ms(default_latencies)} at the default)" if rt else ""),
                          steal.describe("as the units", "default") if rt else steal.describe("default"))),
        *([Figure("lowlevel.cmd_to_can_p99_busy_ms", percentile(busy_latencies, 0.99), "ms", "<= 2",
                  peer="default scheduling", peer_value=percentile(busy_default, 0.99),
                  note=_note(f"the same with every core kept busy by spinning processes, the command source "
                             f"above them (n={len(busy_latencies)}); peer: host and router at the default scheduling",
                             steal.describe("busy, as the units", "busy, default")))]
          if rt else []),
        Figure("lowlevel.cpu_share", statistics.median(batched), "cores", "<= 0.05", peer="a sample per frame",
               peer_value=statistics.median(per_frame),
               note=_note("against the simulator at real time, its feedback frames one Zenoh sample per bus "
                          "cycle; peer: the same with one sample per CAN frame", steal.describe("sim clock"))),
        Figure("lowlevel.cpu_share_system_clock", statistics.median(system_clock), "cores", peer="sim clock",
               peer_value=statistics.median(batched),
               note="the same on the system clock, as on a robot: no clock samples to follow"),
        Figure("lowlevel.bus_cycle_us", _bus_cycle_us(frames, 0.02), "us", peer="back to back",
               peer_value=_bus_cycle_us(frames, 0.0),
               note="thread CPU of one 20 ms bus cycle's 8 frames through the host's core, idle 20 ms "
                    "before each as at 50 Hz; peer: the same cycles one after another (warm caches)"),
        Figure("lowlevel.zenoh_floor", floor, "cores",
               note=f"a Python process that only receives {FLOOR_SAMPLES_PER_S:.0f} Zenoh samples/s, what the host "
                    "hears on the sim clock (100 clock ticks, 50 frame batches, 10 commands)"),
    ]
