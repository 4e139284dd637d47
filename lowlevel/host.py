"""The low-level host process (``python -m lowlevel``): the only host on the
vehicle's CAN bus.

It wires :class:`lowlevel.core.LowLevelCore` to Zenoh: the arbiter's
``geometry_msgs/TwistStamped`` on ``<ns>/planner/cmd`` in, and out the pose
(``nav_msgs/Odometry`` in ``map`` at 50 Hz on ``<ns>/lowlevel/odom``), the
IMU and GPS republished as ``sensor_msgs/Imu`` and ``NavSatFix``, and hazards
(``lagr_msgs/Hazard``). The 50 Hz tick (in the system clock: on the sim
clock it runs as the clock's samples arrive, see ``Clock.run_every``) reads
every frame the bus brought since the last, then sends DRIVE_CMD and the pose:
one wake-up a cycle, where a frame handled as it arrived woke the host once
more a cycle (the Zenoh bus is opened ``polled``), or once a frame (a reader
thread on socketcan).

On a robot::

    python -m lowlevel --can-interface socketcan --can-channel can0 --datum 33.7756,-84.3963
"""

from __future__ import annotations

import argparse
import math
import threading
from collections.abc import Sequence
from pathlib import Path

import can
import numpy as np

from lagr.hosting.argtypes import float_tuple, positive, positive_int
from lagr.hosting.host import Host, HostError
from lagr.timing.clock import RateLoop
from lagr.vehicle.nmea import Fix
from lagr.vehicle.vehicle_profile import add_vehicle_argument
from lagr.wire import messages, pose_cdr
from lowlevel.agilex_core import AgileXCore
from lowlevel.bus import add_bus_arguments, bus_config, open_bus
from lowlevel.core import LowLevelCore, Outputs
from lowlevel.gps_serial import GpsOpenError, SerialGps
from lowlevel.hazards import Hazard
from lowlevel.state import load_state, save_state

# constant, made once: the pose and IMU go out at 50 Hz
TWIST_COVARIANCE = tuple(np.diag([0.01, 0.01, 1e-6, 1e-6, 1e-6, 0.001]).reshape(-1).tolist())
IMU_ORIENTATION_COVARIANCE = tuple(np.diag([1e-4, 1e-4, 1e-2]).reshape(-1).tolist())
IMU_RATE_COVARIANCES = (0.0,) * 9  # angular velocity's and linear acceleration's: not given


GPS_POLL_HZ = 10.0  # a receiver sends 1-10 fixes a second

# The low-level logic for each CAN protocol a vehicle profile may name.
CORES: dict[str, type[LowLevelCore]] = {"lagr": LowLevelCore, "agilex_v2": AgileXCore}


class LowLevel(Host):
    """The LAGR low-level computer: the only host on the vehicle's CAN bus."""

    name = "lowlevel"
    time_reference = True  # its clock stamps the pose: the other hosts measure theirs against it

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        add_vehicle_argument(parser)
        add_bus_arguments(parser)
        group = parser.add_argument_group("pose")
        group.add_argument("--datum", type=float_tuple(2, "--datum"), metavar="LAT,LON",
                           help="map origin (default: the first GPS fix)")
        group.add_argument("--initial-pose", type=float_tuple(3, "--initial-pose"), metavar="X,Y,YAW",
                           help="known start pose in map (default: position from GPS, heading from the GPS track)")
        group.add_argument("--state-file", type=Path, metavar="FILE",
                           help="keep the last pose here (ten times a second) and start from it when the file "
                                "exists, e.g. after a crash; it wins over --initial-pose")
        group.add_argument("--fresh-state", action="store_true",
                           help="do not start from an existing --state-file (a new mission); it is overwritten")
        parser.add_argument("--rate", type=positive, default=50.0, help="drive command and pose rate, Hz (default 50)")
        gps = parser.add_argument_group("GPS receiver of the host's own (NMEA 0183)")
        gps.add_argument("--gps", metavar="URL", help="its serial port or pyserial URL, e.g. /dev/ttyACM0 or "
                         "socket://127.0.0.1:10110 (default: the vehicle's CAN GPS, if it has one)")
        gps.add_argument("--gps-baud", type=positive_int, default=9600, metavar="BPS",
                         help="its baud rate (default 9600)")

    def setup(self) -> None:
        try:
            self.bus_description = bus_config(self.args)
            self.bus = open_bus(self.args, session=self.session, ns=self.keys.ns)
        except can.CanInitializationError as exc:
            raise HostError(str(exc)) from None
        self.pub_odom = self.publisher(self.keys.odom(), "nav_msgs/msg/Odometry")
        self.pub_imu = self.publisher(self.keys.imu(), "sensor_msgs/msg/Imu")
        self.pub_gps = self.publisher(self.keys.gps(), "sensor_msgs/msg/NavSatFix")
        self.pub_hazard = self.publisher(self.keys.hazard(), "lagr_msgs/msg/Hazard")
        # 50 Hz each: packed with struct, not built and encoded through rosbags (lagr.wire.pose_cdr)
        self._odom_cdr = pose_cdr.odometry("map", "base_link")
        self._imu_cdr = pose_cdr.imu("base_link")
        initial_pose, datum = self.args.initial_pose, self.args.datum
        saved = load_state(self.args.state_file) if self.args.state_file and not self.args.fresh_state else None
        if saved is not None:
            initial_pose, datum = saved.pose, datum or saved.datum
            self.log.info("restored the pose (%.2f, %.2f, %.2f) from %s", *saved.pose, self.args.state_file)
        self.core = CORES[self.args.vehicle.protocol](
            self.bus, self.clock.now,
            Outputs(odom=self._publish_odom, imu=self._publish_imu, gps=self._publish_gps,
                    hazard=self._publish_hazard),
            datum=datum, initial_pose=initial_pose, send_at_once=not self.args.lockstep_participant,
            vehicle=self.args.vehicle,
        )
        if saved is not None and saved.filter is not None:
            try:
                self.core.resume(saved.filter, saved.ticks)
                self.log.info("restored the pose filter (GPS bias %.2f, %.2f m; %s)", *self.core.pose.x[4:6],
                              "the encoders will tell how it moved since" if saved.ticks else "no encoder counts")
            except (ValueError, KeyError, TypeError) as exc:
                self.log.warning("state file's filter is unusable (%s); starting from its pose only", exc)
        self.subscribe(self.keys.cmd(), "geometry_msgs/msg/TwistStamped", self._on_cmd)
        self.gps = None
        if self.args.gps:
            try:
                self.gps = SerialGps(self.args.gps, self.args.gps_baud, self._on_gps_fix)
            except GpsOpenError as exc:
                raise HostError(str(exc)) from None
        self.core.start()
        self.log.info("CAN bus %s:%s, vehicle %s (%s protocol)", self.bus_description["interface"],
                      self.bus_description["channel"], self.args.vehicle.name, self.args.vehicle.protocol)

    # --- inputs ------------------------------------------------------------------

    def _on_cmd(self, msg) -> None:
        self.count("commands")
        twist = msg.twist
        if not self.core.command(float(twist.linear.x), float(twist.angular.z), messages.seconds(msg.header.stamp)):
            self.count("dropped")

    def _read_frames(self) -> None:
        """Hand the core every frame that came since the last tick, in order."""
        try:
            if hasattr(self.bus, "drain"):  # the zenoh bus: the cycle's frames in one call
                frames = self.bus.drain()
            else:  # python-can's way on any bus: recv without waiting until nothing is left
                frames = []
                while (frame := self.bus.recv(timeout=0)) is not None:
                    frames.append(frame)
        except can.CanError as exc:
            self.count("bus_errors")
            self._log_rarely("bus_errors", "CAN receive failed: %s", exc)
            return
        for frame in frames:
            self._on_frame(frame)

    def _on_frame(self, frame: can.Message) -> None:
        try:
            self.core.on_frame(frame)
        except Exception:  # a bug on one frame must not stop the bus
            self.count("handler_errors")
            self.log.exception("frame 0x%X failed", frame.arbitration_id)

    def run(self) -> None:
        saver = None
        if self.args.state_file is not None:
            saver = threading.Thread(target=self._keep_state, name="state-saver", daemon=True)
            saver.start()
        super().run()
        if saver is not None:
            saver.join(timeout=1.0)

    def loops(self) -> list[RateLoop]:
        # Short: on the sim clock the tick runs on the thread the clock's samples arrive on.
        loops = [RateLoop(self.args.rate, self._tick, short=True)]
        if self.gps is not None:
            loops.append(RateLoop(GPS_POLL_HZ, self._poll_gps))
        return loops

    def _poll_gps(self, now: float) -> None:
        with self.core.lock:
            self.gps.poll(now)

    def _on_gps_fix(self, fix: Fix) -> None:
        self.core.gps_fix(fix.latitude, fix.longitude, {"FixType": fix.quality, "NumSats": fix.satellites,
                                                        "Hdop": fix.hdop, "Altitude": fix.altitude_m})

    def _tick(self, _now: float) -> None:
        self._read_frames()
        try:
            self.core.tick()
        except can.CanError as exc:
            self.count("bus_errors")
            self.log.warning("CAN send failed: %s", exc)

    def _keep_state(self) -> None:
        # Ten times a second (wall time): a restart then begins within 8 cm of where the robot was
        # at 0.8 m/s. A thread of its own: a file written on the tick's thread would hold up the clock.
        while not self.stop_event.wait(0.1):
            self._save_state()

    def _save_state(self) -> None:
        if not self.core.pose.initialised:
            return
        pose, snapshot, ticks = self.core.saved_state()
        try:
            save_state(self.args.state_file, pose, self.core.datum, self.clock.now(), snapshot, ticks)
        except OSError as exc:
            self._log_rarely("state_errors", "could not save the pose to %s: %s", self.args.state_file, exc)
            self.count("state_errors")

    def on_clock_jump(self, old: float, new: float) -> None:
        super().on_clock_jump(old, new)
        self.core.reset_time()

    # --- outputs -----------------------------------------------------------------

    def _publish_odom(self, t: float, pose) -> None:
        x, y, yaw = pose.pose
        self.pub_odom.put_encoded(self._odom_cdr.pack(
            t,
            x, y, 0.0, 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2),  # pose: position, orientation
            *pose.odometry_covariance().tolist(),
            pose.v, 0.0, 0.0, 0.0, 0.0, pose.omega,  # twist: linear, angular
            *TWIST_COVARIANCE,
        ))

    def _publish_imu(self, t: float, gyro, accel, yaw: float) -> None:
        self.pub_imu.put_encoded(self._imu_cdr.pack(
            t,
            0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2), *IMU_ORIENTATION_COVARIANCE,
            *gyro, *IMU_RATE_COVARIANCES,
            *accel, *IMU_RATE_COVARIANCES,
        ))

    def _publish_gps(self, t: float, lat: float, lon: float, alt: float, status: dict) -> None:
        msg = messages.default("sensor_msgs/msg/NavSatFix", header=messages.header(t, "gps"), latitude=lat,
                               longitude=lon, altitude=alt)
        msg.status.status = 0 if status.get("FixType", 1) >= 1 else -1
        msg.status.service = 1
        hdop = status.get("Hdop", 1.0)
        msg.position_covariance = np.diag([(hdop * 2.5) ** 2, (hdop * 2.5) ** 2, (hdop * 5) ** 2]).reshape(-1)
        msg.position_covariance_type = 1
        self.pub_gps.put(msg)

    def _publish_hazard(self, hazard: Hazard) -> None:
        msg = messages.default("lagr_msgs/msg/Hazard", header=messages.header(hazard.time, "map"), kind=hazard.kind,
                               magnitude=float(hazard.magnitude))
        msg.position.x, msg.position.y = hazard.x, hazard.y
        self.pub_hazard.put(msg)
        self.log.info("hazard %s at (%.2f, %.2f)", ("bumper", "motor current", "wheel slip")[hazard.kind],
                      hazard.x, hazard.y)

    def status_values(self) -> dict[str, object]:
        core = getattr(self, "core", None)
        if core is None:
            return {}
        values = core.status()
        if getattr(self, "gps", None) is not None:
            values.update(self.gps.status())
        values["bus"] = f"{self.bus_description['interface']}:{self.bus_description['channel']}"
        values["bus_state"] = str(getattr(self.bus, "state", "unknown")).rsplit(".", 1)[-1]
        return values

    def status_counters(self) -> dict[str, int]:
        core = getattr(self, "core", None)
        counters = core.status_counters() if core is not None else {}
        if getattr(self, "gps", None) is not None:
            counters.update(self.gps.status_counters())
        if isinstance(getattr(self.bus, "malformed", None), int):  # the zenoh bus: samples that did not decode
            counters["can_samples_malformed"] = self.bus.malformed
        return counters

    def teardown(self) -> None:
        if getattr(self, "gps", None) is not None:
            self.gps.close()
        if getattr(self, "bus", None) is not None:
            self.bus.shutdown()


def main(argv: Sequence[str] | None = None) -> int:
    return LowLevel.main(argv)
