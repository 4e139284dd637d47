"""Low-level host figures: command-to-CAN latency and CPU share at 50 Hz.

Latency: the benchmark publishes ``TwistStamped`` commands on Zenoh whose
turn direction flips every time; the first DRIVE_CMD whose wheel speeds
move toward the new command (on the AgileX protocol, the first 0x111 whose
angular velocity does) is the one that carries it, and its stamp
(the host's send time, same machine clock) minus the publish time is the
latency, from the fourth command on. It is measured with the host and the
router as the shipped systemd units run them — at a real-time priority
(``--rt-priority``) and holding the machine's idle cores within 0 µs of waking
(``--cpu-latency-us 0``, where this process may) — and, side by side in
alternating repeats, at the default scheduling with no latency request; then
both again with every core kept busy. Each latency figure's note quotes the
hypervisor's share of CPU time during its runs (``machine.steal_share``): on
a virtual machine whose idle cores halt, the outliers come while it takes the
cores, and the latency request is what keeps them from halting.
CPU: the host's share of one core while it runs against the simulator at real time
(50 Hz drive frames and pose, 410 feedback frames a second, commands at
10 Hz) on the simulator's clock, and on the system clock as on a robot (no
clock samples to follow); the median of alternating repeats of each. The
figure guards against regressions (``<= 0.08``): a robot's low-level
computer has a core of its own, and on a virtual machine most of the share
is the cost of waking up 50-110 times a second, not the host's work
(docs/lowlevel.md, performance notes).
"""

from __future__ import annotations

import os
import statistics
import threading
import time

import zenoh

from bench.figures import Figure, percentile
from bench.machine import StealTally, spinning_cores
from deploy.processes import Child, cpu_seconds, python_module, router_process
from lagr.hosting import cpu_latency, realtime
from lagr.hosting.session import open_client, wait_for_subscribers
from lagr.vehicle import agilex, can_db
from lagr.vehicle.can_zenoh import ZenohBus
from lagr.vehicle.vehicle_profile import load_vehicle
from lagr.wire import messages
from lagr.wire.keys import Keys

KEYS = Keys()
TWIST = "geometry_msgs/msg/TwistStamped"
RT_PRIORITY = "50"  # the systemd units' (deploy/systemd)
CPU_LATENCY_US = "0"  # theirs too
# Not counted: start-up, not the steady state. The first command after the host started took 7-43 ms
# while rosbags built its type's codec (now built at setup, messages.prepare); it still sometimes
# takes several (7.5 ms in one of four runs), which would be one of every run's worst few.
WARM_UP = 3
COMMAND_SOURCE_PRIORITY = 60
# Per CAN protocol: the frame that carries a command, the signal that shows its turn, and which way that
# signal moves for a positive yaw rate (the left wheel's speed falls; the base's angular velocity rises).
COMMAND_FRAMES = {
    "lagr": (can_db.database, "DRIVE_CMD", "LeftSpeed", -1.0),
    "agilex_v2": (agilex.database, "MOTION_COMMAND", "AngularVelocity", 1.0),
}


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


def units_scheduling() -> list[str]:
    """The host's and router's options as the systemd units run them, as far as this process may."""
    return ["--rt-priority", RT_PRIORITY, *(["--cpu-latency-us", CPU_LATENCY_US] if cpu_latency.permitted() else [])]


def _latency(count: int, rt: bool = False, busy: bool = False, vehicle: str = "lagr") -> list[float]:
    """Command-to-frame latencies (ms); ``rt``: host and router as the systemd units run them
    (:func:`units_scheduling`); ``busy``: every core busy meanwhile, and this process, the command
    source (the planner, on a computer of its own on a robot), at a real-time priority above
    theirs, so what is measured is the host's own wait."""
    scheduling = units_scheduling() if rt else []
    database, frame_name, signal, sign = COMMAND_FRAMES[load_vehicle(vehicle).protocol]
    db = database()
    command_id = db.frame_id(frame_name)
    with router_process(args=scheduling) as endpoint, spinning_cores((os.cpu_count() or 1) if busy else 0):
        host = Child(python_module("lowlevel", "--connect", endpoint, "--vehicle", vehicle, *scheduling),
                     name="lowlevel")
        session = open_client(endpoint)
        bus = ZenohBus("vehicle", session=session)
        frames: list[tuple[float, float]] = []
        lock = threading.Condition()
        stop = threading.Event()

        def reader():
            while not stop.is_set():
                frame = bus.recv(0.05)
                if frame is not None and frame.arbitration_id == command_id:
                    with lock:
                        frames.append((frame.timestamp, db.decode(frame)[1][signal]))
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
                direction = sign * omega  # which way the carrying frame's signal moves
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


def _cpu_share(wall_s: float, clock: str = "sim") -> float:
    """The host's CPU against the simulator at real time, on the simulator's clock or (``clock="wall"``,
    as on a robot, where nothing publishes a clock) the system clock."""
    with router_process() as endpoint:
        sim = Child(python_module("sim_bridge", "--connect", endpoint, "--no-cameras"), name="sim")
        host = Child(python_module("lowlevel", "--connect", endpoint, "--clock", clock), name="lowlevel")
        session = open_client(endpoint)
        try:
            sim.wait_for_line("started", 30)
            host.wait_for_line("started", 30)
            pub = session.declare_publisher(KEYS.cmd(), encoding=zenoh.Encoding(messages.encoding_for(TWIST)))
            sim_time = [0.0]
            sub = session.declare_subscriber(KEYS.clock(), lambda s: sim_time.__setitem__(0, messages.seconds(
                messages.decode_sample(s.payload.to_bytes(), str(s.encoding), "rosgraph_msgs/msg/Clock").clock)))
            time.sleep(1.0)
            cpu0, t0 = cpu_seconds(host.proc.pid), time.monotonic()
            while time.monotonic() - t0 < wall_s:
                # stamped in the host's clock, or its freshness check drops them
                pub.put(_twist(0.4, 0.2, sim_time[0] if clock == "sim" else time.time()))
                time.sleep(0.1)
            cpu1, t1 = cpu_seconds(host.proc.pid), time.monotonic()
            sub.undeclare()
        finally:
            session.close()
            host.stop()
            sim.stop()
    return (cpu1 - cpu0) / (t1 - t0)


def _over_2_ms(latencies: list[float]) -> int:
    return sum(ms > 2.0 for ms in latencies)


def _note(*parts: str) -> str:
    """A figure's note from its parts, the empty ones left out."""
    return "; ".join(part for part in parts if part)


def run(quick: bool = False) -> list[Figure]:
    rt = realtime.permitted()
    latencies, default_latencies, busy_latencies, busy_default = [], [], [], []
    steal = StealTally()  # the latency outliers come when the hypervisor takes the cores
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
    with steal.measure("agilex"):
        agilex_latencies = _latency(count, rt=rt, vehicle="agilex_scout2")
    wall = 3.0 if quick else 10.0
    sim_clock, system_clock = [], []
    for _ in range(1 if quick else 3):  # alternate, so a noisy spell hits both
        with steal.measure("sim clock"):
            sim_clock.append(_cpu_share(wall))
        system_clock.append(_cpu_share(wall, clock="wall"))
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
        Figure("lowlevel.cmd_to_can_p99_agilex_ms", percentile(agilex_latencies, 0.99), "ms", "<= 2",
               note=_note(f"the same on the AgileX protocol (--vehicle agilex_scout2: Zenoh command -> 0x111 sent), "
                          f"{_over_2_ms(agilex_latencies)} of {len(agilex_latencies)} over 2 ms; {scheduling}",
                          steal.describe("agilex"))),
        Figure("lowlevel.cpu_share", statistics.median(sim_clock), "cores", "<= 0.08",
               note=_note("against the simulator at real time, on its clock; a regression guard",
                          steal.describe("sim clock"))),
        Figure("lowlevel.cpu_share_system_clock", statistics.median(system_clock), "cores", peer="sim clock",
               peer_value=statistics.median(sim_clock),
               note="the same on the system clock, as on a robot: no clock samples to follow"),
    ]
