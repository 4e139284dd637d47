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

from lagr import can_db, messages
from lagr.can_zenoh import ZenohBus
from lagr.clock import SimClock
from lagr.keys import Keys
from lagr.session import open_client

Schedule = Callable[[float], tuple[float, float]]


class Driver:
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

            def ack(tick_ns: int) -> None:
                if self.ack_delay_s:
                    time.sleep(self.ack_delay_s)
                done.put(messages.encode(messages.default("lagr_msgs/msg/LockstepTick", host=name, tick=tick_ns)),
                         encoding=messages.encoding_for("lagr_msgs/msg/LockstepTick"))

            self.clock.enable_lockstep(ack)
            self._entities.append(self.session.liveliness().declare_token(self.keys.lockstep_member(name)))
        self.counters = can_db.CounterSource()
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def _loop(self) -> None:
        for t in self.clock.every(50.0, self.stop):
            command = self.schedule(t)
            if command is None:
                continue
            left, right = command
            self.bus.send(can_db.encode("DRIVE_CMD", {"LeftSpeed": left, "RightSpeed": right, "Enable": 1,
                                                      "Counter": self.counters.next("DRIVE_CMD")}))
            self.sent += 1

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
