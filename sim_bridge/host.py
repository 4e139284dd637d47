"""The simulator host process (``python -m sim_bridge``): the vehicle itself.

Each tick (10 ms of sim time) it steps the pymunk physics at the physics rate,
exchanges CAN frames with the low-level host exactly as the real vehicle
would (``can.Bus(interface="zenoh")``), starts rendering the stereo pairs
when due and publishes those whose camera latency has passed (see
``sim_bridge.camera_pipeline``), publishes ground truth for evaluation, and
only then publishes the clock for that tick. Free-running (``--rtf X``) it
paces sim time at X × wall time; in lock-step (``--lockstep``) it waits
after each tick for every participating host that has work due at it (see
``sim_bridge.lockstep``).
"""

from __future__ import annotations

import argparse
import functools
import math
import time
from collections.abc import Sequence

import numpy as np

from lagr.hosting.argtypes import image_size, non_negative, non_negative_int, port, positive
from lagr.hosting.host import Host, HostError
from lagr.timing.clock import CLOCK_PERIOD_S, SimClock
from lagr.vehicle.can_zenoh import ZenohBus
from lagr.vehicle.vehicle_profile import add_vehicle_argument
from lagr.wire import images, messages
from lagr.wire.keys import PAIRS
from sim_bridge.agilex_can import AgileXCanSide
from sim_bridge.camera_pipeline import CameraPipeline
from sim_bridge.cameras import CameraRig, RigParams
from sim_bridge.lockstep import LockstepCoordinator
from sim_bridge.markers import world_markers
from sim_bridge.nmea_server import NmeaServer
from sim_bridge.render import Scene
from sim_bridge.sensors import Sensors
from sim_bridge.vehicle import Vehicle
from sim_bridge.vehicle_can import VehicleCanSide
from sim_bridge.world import WorldError, load_world

TICK_S = CLOCK_PERIOD_S  # the clock every host follows is published every tick


camera_size = image_size((64, 48), (640, 480), "camera size")


# The vehicle's side of the bus for each CAN protocol a vehicle profile may name.
CAN_SIDES = {"lagr": VehicleCanSide, "agilex_v2": AgileXCanSide}


class SimBridge(Host):
    """The LAGR vehicle in a pymunk world: physics, cameras, CAN side, clock."""

    name = "sim"
    clock_source = True

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        group = parser.add_argument_group("simulation")
        group.add_argument("--world", default="cul_de_sac", help="shipped world name or path to a world YAML")
        add_vehicle_argument(group)
        group.add_argument("--rtf", type=positive, default=1.0, help="free-run at this real-time factor (default 1)")
        group.add_argument("--seed", type=non_negative_int, default=0,
                           help="seed of sensor and image noise (default 0)")
        group.add_argument("--camera-size", type=camera_size, default=None, metavar="WxH",
                           help="image size per camera, up to 640x480 (default: the vehicle profile's cameras; "
                                "320x240 for the shipped profiles)")
        group.add_argument("--camera-hz", type=positive, default=4.0, help="stereo pair rate per pair (default 4)")
        group.add_argument("--camera-latency", type=non_negative, default=0.05, metavar="S",
                           help="publish a pair S sim seconds after its capture, rendering meanwhile on a worker "
                                "thread (default 0.05; 0: in the tick that captured it)")
        group.add_argument("--no-cameras", action="store_true", help="do not render (physics and CAN only)")
        group.add_argument("--camera-stamps", choices=("sim", "wall"), default="sim",
                           help="stamp the stereo pairs in sim time, or (wall, free-running at --rtf 1 only) in "
                                "this computer's system time, as cameras on a robot do, for hosts on --clock wall "
                                "(default sim)")
        group.add_argument("--nmea-port", type=port, default=None, metavar="PORT",
                           help="also serve the GPS as NMEA 0183 on tcp 127.0.0.1:PORT (0 picks one), for a "
                                "low-level host's --gps socket://127.0.0.1:PORT")
        group.add_argument("--physics-hz", type=positive, default=200.0, help="physics step rate (default 200)")
        group.add_argument("--can-channel", default="vehicle", help="CAN channel on the zenoh bus (default vehicle)")
        group.add_argument("--duration", type=positive, default=None, metavar="S", help="stop after S sim seconds")
        group.add_argument("--expect", action="append", default=[], metavar="HOST",
                           help="in lock-step, wait for this participant before the first tick (repeatable)")
        group.add_argument("--expect-timeout", type=positive, default=60.0, metavar="S",
                           help="how long to wait for --expect hosts (default 60)")
        group.add_argument("--drop-after", type=positive, default=10.0, metavar="S",
                           help="in lock-step, drop a participant silent for S wall seconds (default 10)")

    def __init__(self, args: argparse.Namespace) -> None:
        super().__init__(args)
        try:
            self.world = load_world(args.world, args.vehicle)
        except WorldError as exc:
            raise HostError(str(exc)) from None
        self.lockstep = bool(args.lockstep_participant)
        if args.camera_stamps == "wall" and (self.lockstep or args.rtf != 1.0):
            raise HostError("--camera-stamps wall needs free-running at --rtf 1: sim time must keep to the wall clock")
        self.clock_for_stamps = self.clock  # this computer's system clock (shifted by --clock-shift-ms, if asked)
        self.camera_epoch = 0.0  # added to sim time in the pairs' stamps: the wall time of sim time 0 (wall stamps)
        self.sim_clock = SimClock()
        self.clock = self.sim_clock
        self.sim_time = 0.0
        self.ticks = 0
        self.rtf_measured = 0.0

    def setup(self) -> None:
        args = self.args
        self.rng = np.random.default_rng(args.seed)
        self.vehicle = Vehicle(self.world, vehicle=args.vehicle)
        self.sensors = Sensors(self.world, self.vehicle, self.rng)
        self.bus = ZenohBus(args.can_channel, session=self.session, ns=self.keys.ns)
        self.can_side = CAN_SIDES[args.vehicle.protocol](self.bus, self.vehicle, self.sensors)
        self.nmea = None
        if args.nmea_port is not None:
            try:
                self.nmea = NmeaServer(args.nmea_port)
            except OSError as exc:
                raise HostError(f"cannot serve NMEA on 127.0.0.1:{args.nmea_port}: {exc.strerror}") from None
            self.log.info("GPS as NMEA 0183 on tcp 127.0.0.1:%d", self.nmea.port)
        # the vehicle's rig (the simulator's default unless its profile says)
        self.rig = CameraRig(RigParams.from_mount(args.vehicle.cameras, args.camera_size))
        self.scene = None if args.no_cameras else Scene(self.world, args.seed)
        # The cameras' own noise stream: renders run on a worker thread, apart from the sensors' draws.
        self.camera_rng = np.random.default_rng([args.seed, 1])
        self.camera_pipeline = CameraPipeline(args.camera_latency)
        self.camera_due = {pair: i * 0.5 / args.camera_hz for i, pair in enumerate(PAIRS)}
        self.pub_clock = self.publisher(self.keys.clock(), "rosgraph_msgs/msg/Clock")
        self.pub_stereo = {p: self.publisher(self.keys.stereo(p), "lagr_msgs/msg/StereoPair") for p in PAIRS}
        self.pub_depth = {p: self.publisher(self.keys.truth(f"{p}/depth"), "sensor_msgs/msg/Image") for p in PAIRS}
        self.pub_label = {p: self.publisher(self.keys.truth(f"{p}/label"), "sensor_msgs/msg/Image") for p in PAIRS}
        self.pub_truth = self.publisher(self.keys.truth("state"), "lagr_msgs/msg/SimTruth")
        self.pub_markers = self.publisher(self.keys.truth("markers"), "visualization_msgs/msg/MarkerArray")
        self.subscribe(self.keys.sim_control(), "lagr_msgs/msg/SimControl", self._on_control)
        self.coordinator = (
            LockstepCoordinator(self.session, self.keys, drop_after_s=args.drop_after) if self.lockstep else None
        )
        self.log.info("world %s (%d obstacles), %s, seed %d", self.world.name, len(self.world.obstacles),
                      "lock-step" if self.lockstep else f"free-running at {args.rtf:g}x", args.seed)

    def time_sync_clock(self):
        """The clock whose offset matters: the one the pairs are stamped with, when it is the system's."""
        return self.clock_for_stamps if self.args.camera_stamps == "wall" else None

    def _on_control(self, msg) -> None:
        if not all(math.isfinite(v) for v in (msg.rc_left_speed, msg.rc_right_speed)):
            self.count("dropped")
            return
        self.can_side.estop = bool(msg.estop)
        self.can_side.rc_active = bool(msg.rc_active)
        self.can_side.rc_speeds = (float(msg.rc_left_speed), float(msg.rc_right_speed))

    # --- one tick -----------------------------------------------------------------

    def _physics(self, until: float) -> None:
        dt = 1.0 / self.args.physics_hz
        while self.vehicle.time + dt / 2 < until:
            self.can_side.poll(self.vehicle.time)
            self.can_side.apply(self.vehicle.time)
            self.vehicle.step(dt)

    def _cameras(self, t: float) -> None:
        if self.scene is None:
            return
        for pair in PAIRS:
            if t + 1e-9 < self.camera_due[pair]:
                continue
            self.camera_due[pair] += 1.0 / self.args.camera_hz
            self.camera_pipeline.capture(t, pair, functools.partial(self._render, t, pair, self.vehicle.pose))
        for pair, (stereo, depth, label) in self.camera_pipeline.due(t):
            self.pub_stereo[pair].put_encoded(stereo)
            self.pub_depth[pair].put_encoded(depth)
            self.pub_label[pair].put_encoded(label)

    def _render(self, t: float, pair: str, pose: tuple[float, float, float]) -> list[bytes]:
        """One pair seen from ``pose`` at ``t``, as encoded stereo, depth and label messages (worker thread)."""
        left, right = self.rig.render_pair(self.scene, pose, pair, self.camera_rng)
        frame = f"{pair}_left_optical"
        return [messages.encode(msg) for msg in (
            images.stereo_pair_msg(t + self.camera_epoch, pair, left.rgb, right.rgb, self.rig.intrinsics.fx,
                                   self.rig.params.baseline_m, self.rig.left_in_base(pair)),
            images.image_msg(left.depth, t, frame, "32FC1"),
            images.image_msg(left.label, t, frame, "mono8"),
        )]

    def _truth(self, t: float) -> None:
        v = self.vehicle
        x, y, yaw = v.pose
        speed, _ = v.velocity_body()
        self.pub_truth.put(messages.default(
            "lagr_msgs/msg/SimTruth",
            header=messages.header(t, "map"), x=x, y=y, yaw=yaw, v=speed, omega=v.yaw_rate,
            in_contact=v.in_contact, bumper=v.bumper, collisions=v.collisions,
            contact_x=np.array([p[0] for p in v.contact_points], float),
            contact_y=np.array([p[1] for p in v.contact_points], float),
            left_wheel_speed=v.left.speed, right_wheel_speed=v.right.speed,
            left_current=v.left.current(v.params), right_current=v.right.current(v.params),
            ground=v.ground_kind(), watchdog_fault=self.can_side.watchdog_fault, real_time_factor=self.rtf_measured,
        ))

    def _nmea_fix(self, t: float) -> None:
        fix = self.sensors.gps(t)
        position, status = fix["GPS_POSITION"], fix["GPS_STATUS"]
        self.nmea.send_fix(t, position["Latitude"], position["Longitude"], status["Altitude"], int(status["NumSats"]),
                           status["Hdop"], self.vehicle.velocity_body()[0], self.vehicle.pose[2])

    def tick(self) -> None:
        self.ticks += 1
        t = self.ticks * TICK_S
        self._physics(t)
        self.can_side.send_due(t)
        if self.nmea is not None and self.nmea.due(t):
            self._nmea_fix(t)
        self._cameras(t)
        if self.ticks % 2 == 0:
            self._truth(t)
        if self.ticks % 500 == 1:
            self.pub_markers.put(world_markers(self.world, t))
        stamp = messages.time_msg(t)
        self.pub_clock.put(messages.default("rosgraph_msgs/msg/Clock", clock=stamp))
        self.sim_time = t
        self.sim_clock.feed(t)
        if self.coordinator is not None:
            self.coordinator.wait_tick(stamp.sec * 1_000_000_000 + stamp.nanosec, self.stop_event)

    def run(self) -> None:
        if self.coordinator is not None and self.args.expect:
            self.log.info("lock-step: waiting for %s", ", ".join(self.args.expect))
            missing = self.coordinator.wait_for_members(set(self.args.expect), self.stop_event,
                                                        self.args.expect_timeout)
            if missing:
                self.log.warning("lock-step: starting without %s (not there after %.0f s)", ", ".join(sorted(missing)),
                                 self.args.expect_timeout)
        wall_start = time.monotonic()
        if self.args.camera_stamps == "wall":  # sim time 0 is now, on this computer's clock
            self.camera_epoch = self.clock_for_stamps.now()
        window = (wall_start, 0.0)
        while not self.stop_event.is_set():
            self.tick()
            now = time.monotonic()
            if now - window[0] >= 1.0:
                self.rtf_measured = (self.sim_time - window[1]) / (now - window[0])
                window = (now, self.sim_time)
            if self.args.duration is not None and self.sim_time >= self.args.duration - 1e-9:
                self.log.info("reached --duration %.1f s of sim time", self.args.duration)
                break
            if self.coordinator is None:
                delay = wall_start + self.sim_time / self.args.rtf - time.monotonic()
                if delay > 0 and self.stop_event.wait(delay):
                    break

    def status_values(self) -> dict[str, object]:
        side = getattr(self, "can_side", None)
        values: dict[str, object] = {
            "sim_time_s": float(self.sim_time),
            "real_time_factor": float(self.rtf_measured),
            "collisions": int(self.vehicle.collisions) if hasattr(self, "vehicle") else 0,
            "can_sent": int(getattr(side, "sent", 0)),
            "can_commands": int(getattr(side, "commands", 0)),
        }
        if side is not None:
            values["watchdog_fault"] = bool(side.watchdog_fault)
        if getattr(self, "coordinator", None) is not None:
            values["lockstep_members"] = ",".join(sorted(self.coordinator.active()))
            values["lockstep_dropped"] = ",".join(sorted(self.coordinator.dropped))
        return values

    def status_counters(self) -> dict[str, int]:
        side = getattr(self, "can_side", None)
        counters = {f"can_rejected_{k}": int(v) for k, v in side.rejected.items()} if side is not None else {}
        if getattr(self, "bus", None) is not None:
            counters["can_samples_malformed"] = int(self.bus.malformed)  # samples on the CAN key that did not decode
        return counters

    def teardown(self) -> None:
        if getattr(self, "nmea", None) is not None:
            self.nmea.close()
        if getattr(self, "camera_pipeline", None) is not None:
            self.camera_pipeline.close()
        if getattr(self, "coordinator", None) is not None:
            self.log.info("lock-step: %s", self.coordinator.summary())
            self.coordinator.close()
        if getattr(self, "bus", None) is not None:
            self.bus.shutdown()


def main(argv: Sequence[str] | None = None) -> int:
    return SimBridge.main(argv)

