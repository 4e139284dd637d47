"""A lock-step participant that drives the vehicle over the zenoh CAN bus.

It is what the low-level host will be, reduced to a schedule: every 20 ms of
sim time it sends DRIVE_CMD with the wheel speeds ``schedule(t)`` returns,
and it acknowledges clock ticks like any participating host (optionally
slowly, to play a slow host).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from lagr.hosting.session import open_client
from lagr.timing.clock import SimClock
from lagr.vehicle import can_db
from lagr.vehicle.can_zenoh import ZenohBus
from lagr.wire import messages
from lagr.wire.keys import Keys

Schedule = Callable[[float], tuple[float, float]]


class Driver:
    """Sends DRIVE_CMD frames on the CAN bus (plays the low-level host)."""

    def __init__(self, endpoint: str, schedule: Schedule, name: str = "test/driver", ack_delay_s: float = 0.0,
                 lockstep: bool = True) -> None:
        self.keys = Keys()
        self.schedule = schedule
        self.name = name
        self.ack_delay_s = ack_delay_s
        self.session = open_client(endpoint)
        self.clock = SimClock()
        self.clock.attach(self.session, self.keys.clock())
        self.bus = ZenohBus("vehicle", session=self.session)
        self.stop = threading.Event()
        self.sent = 0
        self._entities = []
        if lockstep:
            done = self.session.declare_publisher(self.keys.lockstep_done(name))
            self._entities.append(done)

            def ack(tick_ns: int, next_ns: int) -> None:
                if self.ack_delay_s:
                    time.sleep(self.ack_delay_s)
                done.put(messages.encode(messages.default("lagr_msgs/msg/LockstepTick", host=name, tick=tick_ns,
                                                          next=next_ns)),
                         encoding=messages.encoding_for("lagr_msgs/msg/LockstepTick"))

            self.clock.enable_lockstep(ack, loops=1)  # _loop's; the simulator waits at its first tick for it
            self._entities.append(self.session.liveliness().declare_token(self.keys.lockstep_member(name)))
        self.counters = can_db.CounterSource()
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    rate_hz = 50.0

    def _loop(self) -> None:
        for t in self.clock.every(self.rate_hz, self.stop):
            command = self.schedule(t)
            if command is None:
                continue
            self.send(t, *command)
            self.sent += 1

    def send(self, t: float, left: float, right: float) -> None:
        self.bus.send(can_db.encode("DRIVE_CMD", {"LeftSpeed": left, "RightSpeed": right, "Enable": 1,
                                                  "Counter": self.counters.next("DRIVE_CMD")}))

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=2.0)
        self.clock.close()
        self.bus.shutdown()
        for entity in reversed(self._entities):
            entity.undeclare()
        self.session.close()


class TruthRecorder:
    """Collects the simulator's truth states (t, x, y, yaw, ...)."""

    def __init__(self, session) -> None:
        self.states: list = []
        self._lock = threading.Condition()
        self._sub = session.declare_subscriber(Keys().truth("state"), self._on)

    def _on(self, sample) -> None:
        msg = messages.decode_sample(sample.payload.to_bytes(), str(sample.encoding), "lagr_msgs/msg/SimTruth")
        with self._lock:
            self.states.append(msg)
            self._lock.notify_all()

    def wait_until(self, t: float, timeout: float = 60.0) -> None:
        with self._lock:
            ok = self._lock.wait_for(lambda: self.states and messages.seconds(self.states[-1].header.stamp) >= t,
                                     timeout)
        assert ok, f"simulation did not reach t={t} within {timeout} s"

    def at(self, t: float):
        return min(self.states, key=lambda m: abs(messages.seconds(m.header.stamp) - t))

    def close(self) -> None:
        self._sub.undeclare()


class Commander(Driver):
    """Publishes the arbiter's TwistStamped (v, ω) on <ns>/planner/cmd at 10 Hz (plays the planner)."""

    rate_hz = 10.0

    def __init__(self, endpoint: str, schedule: Schedule, name: str = "test/commander", **kwargs) -> None:
        self._publisher = None
        super().__init__(endpoint, schedule, name, **kwargs)

    def send(self, t: float, v: float, omega: float) -> None:
        if self._publisher is None:
            self._publisher = self.session.declare_publisher(
                self.keys.cmd(), encoding=messages.encoding_for("geometry_msgs/msg/TwistStamped"))
        msg = messages.default("geometry_msgs/msg/TwistStamped", header=messages.header(t, "base_link"))
        msg.twist.linear.x, msg.twist.angular.z = v, omega
        self._publisher.put(messages.encode(msg))

    def close(self) -> None:
        super_close = super().close
        if self._publisher is not None:
            self.stop.set()
            self.thread.join(timeout=2.0)
            self._publisher.undeclare()
            self._publisher = None
        super_close()


class OdomRecorder:
    """Collects the low-level host's pose messages."""

    def __init__(self, session) -> None:
        self.items: list = []
        self._cond = threading.Condition()
        self._sub = session.declare_subscriber(Keys().odom(), self._on_sample)

    def _on_sample(self, sample) -> None:
        msg = messages.decode_sample(sample.payload.to_bytes(), str(sample.encoding), "nav_msgs/msg/Odometry")
        with self._cond:
            self.items.append(msg)
            self._cond.notify_all()

    def first(self, timeout: float = 5.0):
        """The first pose heard (waiting for it up to ``timeout`` seconds)."""
        with self._cond:
            assert self._cond.wait_for(lambda: self.items, timeout), "no odometry arrived"
            return self.items[0]

    def close(self) -> None:
        self._sub.undeclare()
