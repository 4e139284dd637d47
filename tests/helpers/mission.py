"""A ``lagr up`` mission to break things in: the launcher as a child process,
plus a client session on its router that watches ground truth and commands."""

from __future__ import annotations

import json
import os
import re
import signal
import threading
import time
from pathlib import Path

from deploy.processes import Child
from lagr.hosting.session import open_client
from lagr.wire import messages, validate
from lagr.wire.keys import Keys
from lowlevel.commands import CommandLimits
from sim_bridge.host import TICK_S
from sim_bridge.vehicle import Vehicle
from sim_bridge.world import load_world

KEYS = Keys()


def braking_time(speed: float, dt: float = 1.0 / 200.0) -> float:
    """Seconds the simulated vehicle takes from ``speed`` to below 0.05 m/s on grass once its
    wheel set-points go to zero (the real physics, stepped in-process)."""
    vehicle = Vehicle(load_world("open_field"))  # grass, and room to reach the speed
    vehicle.set_wheel_targets(speed, speed)
    for _ in range(int(3.0 / dt)):
        vehicle.step(dt)
    vehicle.set_wheel_targets(0.0, 0.0)
    t = 0.0
    while abs(vehicle.velocity_body()[0]) >= 0.05 and t < 5.0:
        vehicle.step(dt)
        t += dt
    return t


class Mission:
    def __init__(self, out: Path, *args: str, world: str = "cul_de_sac", mode: str = "feedback") -> None:
        self.out = out
        self.launcher = Child(["lagr", "up", "--world", world, "--mode", mode, "--router", "auto", "--out", str(out),
                               *args], name="lagr up")
        self.launcher.wait_for_line("all hosts up", 240)
        self.router = re.search(r"router (tcp/\S+?),", self.launcher.text()).group(1)
        self.session = open_client(self.router)
        self.truth: list[tuple[float, float, float, float, int]] = []  # (t, x, y, v, collisions)
        self.commands: list[float] = []  # sim stamps of the planner's commands
        self.heard: dict[str, list[float]] = {host: [] for host in self.OUTPUTS}  # sim times of each host's output
        self._cond = threading.Condition()
        self._subs = [
            self.session.declare_subscriber(KEYS.truth("state"), self._on_truth),
            self.session.declare_subscriber(KEYS.cmd(), self._on_cmd),
            *[self.session.declare_subscriber(key, self._heard_from(host)) for host, key in self.OUTPUTS.items()],
        ]

    # what shows that a host works: its main output
    OUTPUTS = {"planner": KEYS.cmd(), "eye/left": KEYS.terrain("left"), "eye/right": KEYS.terrain("right"),
               "lowlevel": KEYS.odom()}

    def _heard_from(self, host: str):
        def on_sample(_sample) -> None:
            with self._cond:
                self.heard[host].append(self.sim_time)
        return on_sample

    def recovered_after(self, host: str, t: float, timeout: float = 120.0) -> float:
        """Sim seconds from ``t`` (the fault) until ``host``'s output flows again: its first
        sample after ``t`` that ends a silence of more than a second (a dead host's gap)."""
        def resumed() -> float | None:
            times = self.heard[host]
            return next((b for a, b in zip(times, times[1:], strict=False) if b > t and b - a > 1.0), None)

        with self._cond:
            assert self._cond.wait_for(lambda: resumed() is not None or self.launcher.proc.poll() is not None,
                                       timeout=timeout), f"{host} was not heard from again"
            back = resumed()
            return float("inf") if back is None else back - t

    def _on_truth(self, sample) -> None:
        try:
            m = messages.decode_sample(sample.payload.to_bytes(), str(sample.encoding), "lagr_msgs/msg/SimTruth")
        except messages.DecodeError:  # the fuzz tests put garbage on the keys we watch too
            return
        with self._cond:
            self.truth.append((messages.seconds(m.header.stamp), m.x, m.y, m.v, m.collisions))
            self._cond.notify_all()

    def _on_cmd(self, sample) -> None:
        try:
            m = messages.decode_sample(sample.payload.to_bytes(), str(sample.encoding),
                                       "geometry_msgs/msg/TwistStamped")
        except messages.DecodeError:
            return
        if validate.problem(m) is None:
            self.commands.append(messages.seconds(m.header.stamp))

    @property
    def sim_time(self) -> float:
        return self.truth[-1][0] if self.truth else 0.0

    def wait_sim(self, t: float, timeout: float = 300.0) -> None:
        with self._cond:
            assert self._cond.wait_for(lambda: self.sim_time >= t or self.launcher.proc.poll() is not None,
                                       timeout=timeout), f"sim time did not reach {t}"

    def wait_for_file(self, name: str, timeout: float = 60.0) -> None:
        """Until the run directory holds ``name`` (a host wrote it; no event tells, so look every 0.1 s)."""
        deadline = time.monotonic() + timeout
        while not (self.out / name).exists():
            assert time.monotonic() < deadline, f"{name} did not appear in {self.out} within {timeout} s"
            assert self.launcher.proc.poll() is None, f"the mission ended before {name} appeared"
            time.sleep(0.1)

    def wait_moving(self, speed: float = 0.3, timeout: float = 300.0) -> None:
        """Until the robot drives faster than ``speed`` (or the mission is over)."""
        with self._cond:
            assert self._cond.wait_for(lambda: (bool(self.truth) and abs(self.truth[-1][3]) > speed)
                                       or self.launcher.proc.poll() is not None, timeout=timeout)

    def pid(self, host: str) -> int:
        found = re.findall(rf"launcher \| {re.escape(host)} (?:started|restarted) .*?pid (\d+)", self.launcher.text())
        return int(found[-1])

    def kill(self, host: str) -> float:
        """kill -9 ``host``; returns the sim time it happened."""
        os.kill(self.pid(host), signal.SIGKILL)
        return self.sim_time

    def stop_delay(self, after: float, planner_commands: bool = True) -> float:
        """Sim seconds from losing commands to standing still: from the planner's last command
        around ``after`` (a dead planner), or from ``after`` itself (a dead low-level host)."""
        with self._cond:
            states = [s for s in self.truth if s[0] >= after]
        last_cmd = max([c for c in self.commands if c <= after + 0.2] or [after]) if planner_commands else after
        still = next((s[0] for s in states if s[0] >= last_cmd and abs(s[3]) < 0.05), None)
        return float("inf") if still is None else still - last_cmd

    def notice_and_brake_bound(self, speed: float) -> float:
        """The longest a lost command source may take to bring the vehicle to rest from
        ``speed``: the low-level watchdog, one 50 Hz drive cycle, one sim tick for the frame to
        arrive and one 20 ms truth sample to see it, plus the simulated vehicle's own braking time
        from that speed on grass (its motors and tyres, which no host can shorten)."""
        return CommandLimits().watchdog_s + 0.02 + TICK_S + 0.02 + braking_time(speed)

    def explain(self, summary: dict) -> str:
        """What a failed mission's assertion should say: the outcome's figures and the hosts'
        warnings (a CI log is all there is of a run in a temporary directory)."""
        keys = ("outcome", "sim_time_s", "goal_distance_m", "collisions", "feedback_points", "min_clearance_m",
                "pose_error_m", "restarts")
        warnings = [line for line in self.launcher.text().splitlines()
                    if "WARNING" in line or "ERROR" in line or "restarted" in line]
        return ", ".join(f"{k} {summary.get(k)}" for k in keys) + "\n" + "\n".join(warnings[-30:])

    def finish(self, timeout: float = 600.0) -> dict:
        self.launcher.proc.wait(timeout=timeout)
        for sub in self._subs:
            sub.undeclare()
        self.session.close()
        return json.loads((self.out / "summary.json").read_text())

    def close(self) -> None:
        self.launcher.stop()
