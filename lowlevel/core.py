"""The low-level computer's logic on one CAN bus, without Zenoh.

It reads every frame through the DBC (malformed frames are dropped and
counted per kind), keeps the pose filter and the hazard detector fed,
shapes the planner's commands into DRIVE_CMD frames, and runs the bumper
reflex: the frame that closes the bump switch is answered at once with a
DRIVE_CMD that drives no wheel forward, before any other host hears of it.
Outputs leave through the callbacks of :class:`Outputs`, so the same core
runs on the Zenoh host, on a python-can ``virtual`` bus in tests, and on
``socketcan`` on a robot.
"""

from __future__ import annotations

import logging
import math
import threading
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

import can

from lagr.vehicle import can_db, geo
from lagr.vehicle.vehicle_profile import VehicleProfile, load_vehicle
from lowlevel.commands import CommandRejected, CommandShaper
from lowlevel.hazards import HazardDetector
from lowlevel.pose import PoseFilter

log = logging.getLogger("lowlevel")


def _noop(*_args) -> None:
    pass


@dataclass
class Outputs:
    odom: Callable = _noop  # (t, filter)
    imu: Callable = _noop  # (t, gyro (3,), accel (3,), yaw)
    gps: Callable = _noop  # (t, lat, lon, alt, status dict)
    hazard: Callable = _noop  # (Hazard)


@dataclass
class VehicleState:
    bumper: bool = False
    estop: bool = False
    mode: int = 0
    watchdog_fault: bool = False
    wheel_speeds: tuple[float, float] = (0.0, 0.0)
    currents: tuple[float, float] = (0.0, 0.0)
    gyro: tuple[float, float, float] = (0.0, 0.0, 0.0)
    accel: tuple[float, float, float] = (0.0, 0.0, 9.81)
    gps_status: dict = field(default_factory=dict)


MODE_NAMES = {v: k for k, v in can_db.MODES.items()}
# How far a robot dropped by its host may go and turn before its CAN watchdog stops it: at
# 0.8 m/s and 1.2 rad/s, the watchdog's 0.5 s at worst and the stop itself.
UNSEEN_MOVE_M = 0.3
UNSEEN_TURN_RAD = 0.4
RESUME_WAIT_S = 0.5  # at most this long without odometry after a resume, for the first encoder frame
ENCODER_JUMP_M = 1.0  # wheel travel between two encoder frames no robot makes: the counts jumped


def dispatch_table(handlers: dict[str, Callable], known: list[str]) -> dict[str, Callable]:
    """The declared table of CAN message → handler, refused at once if it names a message the database does
    not define: a message renamed in the DBC must not leave its handler silently unused."""
    unknown = sorted(set(handlers) - set(known))
    if unknown:
        raise ValueError(f"handlers for messages the CAN database does not define: {', '.join(unknown)}")
    return handlers


def _travel(before: tuple[int, int], after: tuple[int, int], per_m: float) -> tuple[float, float]:
    """Left and right wheel travel (m) from encoder counts ``before`` to ``after``, ``per_m`` counts a metre."""
    return (after[0] - before[0]) / per_m, (after[1] - before[1]) / per_m


def _jump(travel: tuple[float, float]) -> bool:
    return max(abs(travel[0]), abs(travel[1])) > ENCODER_JUMP_M


class LowLevelCore:
    """The low-level logic on a bus of the lagr protocol; :class:`lowlevel.agilex_core.AgileXCore`
    is the same logic on an AgileX base's."""

    COUNTS_PER_M = can_db.ENCODER_TICKS_PER_M  # of the wheel travel the vehicle reports
    ODOMETRY_FRAME = "ENCODERS"  # whose cycle is the nominal odometry period
    database = staticmethod(can_db.database)
    def __init__(self, bus: can.BusABC, now: Callable[[], float], outputs: Outputs | None = None,
                 datum: tuple[float, float] | None = None, initial_pose: tuple[float, float, float] | None = None,
                 shaper: CommandShaper | None = None, send_at_once: bool = True,
                 vehicle: VehicleProfile | None = None) -> None:
        self.bus = bus
        self.vehicle = vehicle or load_vehicle()
        # A command's frame goes out as it comes (a planner 20 ms nearer the wheels). In lock-step it
        # waits for the 50 Hz tick: a frame sent between ticks reaches the simulator before or after
        # its next physics step as the machine's threads fall, and the run is not repeatable.
        self.send_at_once = send_at_once
        self.now = now
        self.out = outputs or Outputs()
        self.datum = datum
        self.shaper = shaper or CommandShaper(vehicle=self.vehicle)
        self.pose = PoseFilter()
        if initial_pose is not None:
            self.pose.set_pose(*initial_pose)
        self.hazards = HazardDetector(vehicle=self.vehicle)
        self.state = VehicleState()
        self.rolling = can_db.RollingCounter()
        self.counters = can_db.CounterSource()
        self.errors: Counter[str] = Counter()
        self.frames: Counter[str] = Counter()
        self.commands_rejected: Counter[str] = Counter()
        self.sent = 0
        self.lock = threading.RLock()
        self._ticks: tuple[int, int] | None = None
        self._jumped_ticks: tuple[int, int] | None = None  # a frame's counts that jumped from these
        self._unseen = False  # the first encoder frame after resume() spans the time we were down
        self._resumed_at = -math.inf
        self._last_encoder_time: float | None = None
        self._last_send: float | None = None
        # looked up once: on_frame runs 400 times a second
        self._handlers = dispatch_table(self.frame_handlers(), self.database().message_names())

    # --- frames from the vehicle ---------------------------------------------------

    def frame_handlers(self) -> dict[str, Callable]:
        """Which handler each message of the vehicle's database goes to (the others are only counted)."""
        return {
            "WHEEL_SPEEDS": self._on_wheel_speeds, "MOTOR_CURRENTS": self._on_motor_currents,
            "IMU_RATES": self._on_imu_rates, "IMU_ACCEL": self._on_imu_accel, "ENCODERS": self._on_encoders,
            "VEHICLE_STATUS": self._on_vehicle_status, "GPS_STATUS": self._on_gps_status,
            "GPS_POSITION": self._on_gps_position,
        }

    def on_frame(self, frame: can.Message) -> None:
        if frame.arbitration_id == can_db.frame_id("DRIVE_CMD"):
            return  # our own commands, seen on a bus that echoes them
        try:
            name, signals = can_db.decode(frame)
        except can_db.CanFrameError as exc:
            self.errors[exc.kind] += 1
            return
        if "Counter" in signals and not self.rolling.check(name, signals["Counter"]):
            self.errors["counter_skip"] += 1  # a lost frame before it, or one not of this stream: not used
            return
        self.frames[name] += 1
        handler = self._handlers.get(name)
        if handler is not None:
            with self.lock:
                handler(signals, frame.timestamp)

    def _on_wheel_speeds(self, s, _t) -> None:
        self.state.wheel_speeds = (s["LeftSpeed"], s["RightSpeed"])

    def _on_motor_currents(self, s, _t) -> None:
        self.state.currents = (s["LeftCurrent"], s["RightCurrent"])
        speed = max(abs(v) for v in self.state.wheel_speeds)
        for hazard in self.hazards.currents(*self.state.currents, self.pose.pose, self.now(), speed):
            self.out.hazard(hazard)

    def _on_imu_rates(self, s, _t) -> None:
        self.state.gyro = (s["RollRate"], s["PitchRate"], s["YawRate"])
        self.out.imu(self.now(), self.state.gyro, self.state.accel, self.pose.pose[2])

    def _on_imu_accel(self, s, _t) -> None:
        self.state.accel = (s["AccelX"], s["AccelY"], s["AccelZ"])

    def _on_encoders(self, s, stamp: float) -> None:
        self.wheel_counts((int(s["LeftTicks"]), int(s["RightTicks"])), stamp)

    def wheel_counts(self, ticks: tuple[int, int], stamp: float) -> None:
        """The wheels' cumulative travel counts (``COUNTS_PER_M`` a metre) at ``stamp``: the pose's prediction."""
        if self._ticks is None:
            self._ticks, self._last_encoder_time = ticks, stamp
            return
        dl, dr = _travel(self._ticks, ticks, self.COUNTS_PER_M)
        if _jump((dl, dr)):
            if self._unseen:  # they restarted while we were down (a power cycle): no telling how it moved
                self.errors["encoder_jump"] += 1
                self._ticks, self._last_encoder_time, self._unseen = ticks, stamp, False
                self.pose.widen(UNSEEN_MOVE_M, UNSEEN_TURN_RAD)
                return
            # Not the counts that follow: a stray frame (ENCODERS has no rolling counter), or counts
            # that restarted. Only the next frame can tell: until it follows these counts rather
            # than the last good ones, the last good ones stay, and no travel is lost to a stray.
            held, self._jumped_ticks = self._jumped_ticks, ticks
            if held is None or _jump(travel := _travel(held, ticks, self.COUNTS_PER_M)):
                self.errors["encoder_jump"] += 1
                return
            self._ticks, self._last_encoder_time = held, None  # they restarted: go on from there
            dl, dr = travel
        self._jumped_ticks = None
        dt = self._encoder_period(stamp)
        self._ticks = ticks
        unseen, self._unseen = self._unseen, False
        if unseen:
            self.pose.dead_reckon_unseen(*self.vehicle.twist(dl, dr))
            return
        gyro = self.state.gyro[2]
        wheel_rate = self.vehicle.twist(*self.state.wheel_speeds)[1]
        grip = self.hazards.grip  # < 1 while slipping: scale the travel by what the robot really made
        self.pose.predict(grip * (dl + dr) / 2.0, gyro, dt, slipping=grip < 1.0)
        self.hazards.wheels((dl + dr) / 2.0, wheel_rate, gyro - self.pose.x[3], dt)
        gripping = not self.state.bumper and max(self.state.currents) < self.hazards.params.current_low_a
        if gripping and grip == 1.0:
            self.pose.observe_wheel_yaw_rate(gyro, wheel_rate)

    def saved_state(self) -> tuple[tuple[float, float, float], dict, tuple[int, int] | None]:
        """Pose, filter snapshot and the encoder counts they go with, taken together: what a
        restarted host needs to carry on (see :meth:`resume`)."""
        with self.lock:
            return self.pose.pose, self.pose.snapshot(), self._ticks

    def resume(self, snapshot: dict, ticks: tuple[int, int] | None) -> None:
        """Carry on from :meth:`saved_state` of a host that died. With its encoder counts the
        first frame tells how far the robot went and turned while nobody listened (it coasts
        and turns until its CAN watchdog stops it); without them the pose is widened by as much
        as that could be. ValueError if the snapshot is unusable."""
        with self.lock:
            if ticks is None:
                self.pose.restore(snapshot, moved_m=UNSEEN_MOVE_M, turned_rad=UNSEEN_TURN_RAD)
                return
            self.pose.restore(snapshot)
            self._ticks, self._unseen, self._last_encoder_time = (int(ticks[0]), int(ticks[1])), True, None
            self._resumed_at = self.now()

    def _encoder_period(self, stamp: float) -> float:
        """Time since the last encoder frame: its stamps where they are plausible, else the DBC cycle.

        socketcan stamps frames on arrival and the zenoh bus carries the
        sender's stamps, both good; a bus that stamps with another clock (or
        not at all) falls back on the nominal 20 ms, as does a jittery one.
        """
        nominal = self.database().cycle_time_s(self.ODOMETRY_FRAME)
        previous, self._last_encoder_time = self._last_encoder_time, stamp
        if previous is None or not stamp or not math.isfinite(stamp):
            return nominal
        dt = stamp - previous
        return dt if 0.5 * nominal <= dt <= 5.0 * nominal else nominal

    def _on_vehicle_status(self, s, _t) -> None:
        bumper = s["Bumper"] >= 0.5
        rising = bumper and not self.state.bumper
        self.state.bumper = bumper
        self.state.estop = s["EStop"] >= 0.5
        self.state.mode = int(s["Mode"])
        self.state.watchdog_fault = s["WatchdogFault"] >= 0.5
        self.shaper.bumper = bumper
        self.shaper.vehicle_stopped = self.state.estop or self.state.mode != can_db.MODES["AUTO"]
        if rising:
            self.send_drive()  # the reflex: within this CAN cycle, not the next planner cycle
            log.warning("bump switch closed: forward motion refused")
        for hazard in self.hazards.bumper(bumper, self.pose.pose, self.now()):
            self.out.hazard(hazard)

    def _on_gps_status(self, s, _t) -> None:
        self.state.gps_status = s

    def _on_gps_position(self, s, _t) -> None:
        if self.state.gps_status.get("FixType", 1) == 0:
            return
        self.gps_fix(s["Latitude"], s["Longitude"], self.state.gps_status)

    def gps_fix(self, lat: float, lon: float, status: dict) -> None:
        """A GPS fix (from the vehicle's bus or a receiver of the host's own, ``lowlevel.gps_serial``)."""
        if self.datum is None:
            self.datum = (lat, lon)
            log.info("map datum from the first GPS fix: %.7f, %.7f", lat, lon)
        gx, gy = geo.latlon_to_enu(lat, lon, *self.datum)
        now = self.now()
        for hazard in self.hazards.gps(gx, gy, self.pose.pose, now):
            self.out.hazard(hazard)
        if self.hazards.unexplained_m > 0.0:
            # Slip is found only after a window of it, its over-travel already in the pose: say
            # the position is that unsure at every fix while it lasts, so the fixes move the
            # position back rather than teach the filter a GPS bias. In mud, without this, a
            # metre of spun travel stayed in the pose for two minutes. When it is first found,
            # the bias the filter learnt in the window, the mud's, is taken back too.
            if self.hazards.slip_began:
                self.pose.forget_bias_since(self.hazards.slip_since, now)
            self.pose.widen(self.hazards.unexplained_m, 0.0)
        self.pose.observe_gps(gx, gy, now)
        self.out.gps(now, lat, lon, status.get("Altitude", 0.0), status)

    # --- commands to the vehicle -----------------------------------------------------

    def start(self) -> None:
        """What the vehicle needs before the first command (nothing, on the lagr protocol)."""

    def command(self, v: float, omega: float, stamp: float) -> bool:
        """A planner command; sent at once if ``send_at_once`` (accepted) or counted (rejected)."""
        with self.lock:
            try:
                self.shaper.accept(v, omega, stamp, self.now())
            except CommandRejected as exc:
                self.commands_rejected[exc.kind] += 1
                return False
            if self.send_at_once:
                self.send_drive()
            return True

    def send_drive(self) -> None:
        with self.lock:
            now = self.now()
            dt = 0.02 if self._last_send is None else min(0.1, max(0.0, now - self._last_send))
            self._last_send = now
            left, right, enable = self.shaper.step(now, dt)
            frame = self.drive_frame(left, right, enable, now)
        self.bus.send(frame)
        self.sent += 1

    def drive_frame(self, left: float, right: float, enable: bool, now: float) -> can.Message:
        """The frame that asks the vehicle for these wheel speeds."""
        return can_db.encode("DRIVE_CMD", {"LeftSpeed": left, "RightSpeed": right, "Enable": int(enable),
                                           "Counter": self.counters.next("DRIVE_CMD")}, timestamp=now)

    def tick(self) -> None:
        """The 50 Hz cycle: a drive frame and the pose."""
        self.send_drive()
        with self.lock:
            # after resume() the pose is the one from before the outage until the first encoder
            # frame brings it up to date: hold it back a moment rather than publish a stale pose
            waiting = self._unseen and self.now() - self._resumed_at < RESUME_WAIT_S
            if self.pose.initialised and not waiting:
                self.out.odom(self.now(), self.pose)

    def reset_time(self) -> None:
        """The clock went backwards: forget time-based state (a replay restarted)."""
        with self.lock:
            self.shaper.last_command_time = None
            self._last_send = None
            self._last_encoder_time = None
            self._ticks = None
            self._unseen = False
            self.hazards = HazardDetector(self.hazards.params, self.vehicle)

    def status(self) -> dict[str, object]:
        """The status fields (``lagr/wire/status.py``, lowlevel)."""
        with self.lock:
            return {
                "mode": MODE_NAMES.get(self.state.mode, str(self.state.mode)),
                "estop": bool(self.state.estop),
                "bumper": bool(self.state.bumper),
                "vehicle_watchdog_fault": bool(self.state.watchdog_fault),
                "watchdog_trips": int(self.shaper.watchdog_trips),
                "watchdog_active": bool(self.shaper.watchdog_tripped),
                "drive_frames_sent": int(self.sent),
                "pose_initialised": bool(self.pose.initialised),
                "heading_known": bool(self.pose.heading_known),
                "gps_used": int(self.pose.gps_used),
                "gps_rejected": int(self.pose.gps_rejected),
                "hazards": ",".join(f"{k}:{v}" for k, v in self.hazards.counts.items()),
            }

    def status_counters(self) -> dict[str, int]:
        """Each CAN error kind, each refused command kind and each message's frames, counted."""
        with self.lock:
            return {**{f"can_error_{k}": v for k, v in sorted(self.errors.items())},
                    **{f"cmd_rejected_{k}": v for k, v in sorted(self.commands_rejected.items())},
                    **{f"frames_{k}": v for k, v in sorted(self.frames.items())}}

