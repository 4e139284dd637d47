"""The eye host process (``python -m eye --pair left|right``): one LAGR eye
computer, serving one stereo pair.

Stereo pairs arrive on ``<ns>/sim/camera/<pair>/stereo`` (from the
simulator or a camera driver); the robot pose comes from
``<ns>/lowlevel/odom`` and is interpolated at each image's stamp; hazards
from ``<ns>/lowlevel/hazard`` teach the colour model. Each processed pair
gives a ``lagr_msgs/TerrainPatch`` on ``<ns>/eye/<pair>/terrain`` and a
``lagr_msgs/TraversabilityPatch`` on ``<ns>/eye/<pair>/traversability``,
stamped with the image time. Only the newest pair is kept: when the host
falls behind it drops pairs (counted) rather than queueing stale ones.
"""

from __future__ import annotations

import argparse
import threading
import time
from collections.abc import Sequence

import numpy as np

from eye.geometry import PoseHistory, pose_transform, yaw_of
from eye.processor import Calibration, EyeProcessor, EyeResult
from eye.rig import RigError, RigOverrides
from eye.terrain import MIN_GROUND_POINTS
from eye.video_source import CalibrationError, VideoStereoSource, load_calibration
from lagr.hosting.argtypes import bounded, image_size, non_negative, positive
from lagr.hosting.host import Host, HostError
from lagr.timing import time_sync
from lagr.timing.clock import RateLoop
from lagr.vehicle.vehicle_profile import add_vehicle_argument
from lagr.wire import images, messages
from lagr.wire.keys import PAIRS

WHEEL_SLIP = 2  # lagr_msgs/Hazard.WHEEL_SLIP


pair_size = image_size((32, 24), (4096, 4096))


class Eye(Host):
    """One LAGR eye computer, serving one stereo pair."""

    name = "eye"

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--pair", choices=PAIRS, required=True, help="which stereo pair this eye serves")
        parser.add_argument("--image-size", type=pair_size, default=(320, 240), metavar="WxH",
                            help="expected image size; other sizes are dropped and counted (default 320x240)")
        parser.add_argument("--poll-hz", type=positive, default=20.0,
                            help="how often to look for a new pair, in the system clock (default 20)")
        parser.add_argument("--latency", type=non_negative, default=0.1, metavar="S",
                            help="in sim time, publish a pair's terrain S seconds after taking it up, so "
                                 "lock-step runs on while the eye works (default 0.1; no effect on wall time)")
        video = parser.add_argument_group("real cameras (--source video)")
        video.add_argument("--source", choices=("zenoh", "video"), default="zenoh",
                           help="stereo pairs from Zenoh (simulator, camera driver) or from VideoCapture")
        video.add_argument("--video-left", metavar="CAM", help="left camera: device index, path, file or URL")
        video.add_argument("--video-right", metavar="CAM", help="right camera")
        video.add_argument("--calibration", metavar="FILE", help="stereo calibration YAML "
                           "(see eye/calibration_example.yaml)")
        video.add_argument("--video-fps", type=non_negative, default=0.0,
                           help="pace reading at this rate (for files; 0 = as fast as the cameras give)")
        rig = parser.add_argument_group("the rig's settings (each derived from the calibration and the vehicle; "
                                        "docs/eye.md, Your own cameras)")
        add_vehicle_argument(rig)
        metres = bounded(0.05, 500.0)
        rig.add_argument("--work-width", type=bounded(16, 8192, integer=True), metavar="PX",
                         help="process pairs at this width (default: the largest the 4 Hz budget allows)")
        rig.add_argument("--min-range", type=metres, metavar="M",
                         help="the nearest depth the disparity search covers (default: where the cameras first "
                              "see the body's height, and no nearer than its front plus margin)")
        rig.add_argument("--num-disparities", type=bounded(16, 512, integer=True), metavar="N",
                         help="the disparity search range, a multiple of 16 (default: from --min-range)")
        rig.add_argument("--max-range", type=metres, metavar="M",
                         help="the terrain's far limit (default: where stereo's depth error reaches 0.54 m)")
        rig.add_argument("--ground-band", type=metres, metavar="M",
                         help="fit the ground plane to points within this range (default: half the far limit)")
        rig.add_argument("--label-range", type=metres, metavar="M",
                         help="the colour model learns within this range (default: three quarters of the far "
                              "limit, and only where stereo is precise)")
        rig.add_argument("--max-height", type=metres, metavar="M",
                         help="the height window's top (default: the body's height plus 0.3 m, or 0.1 m below "
                              "the cameras if higher)")

    @classmethod
    def host_name(cls, args: argparse.Namespace) -> str:
        return f"eye/{args.pair}"

    def setup(self) -> None:
        a = self.args
        if a.num_disparities is not None and a.num_disparities % 16:
            raise HostError(f"--num-disparities {a.num_disparities}: must be a multiple of 16")
        overrides = RigOverrides(a.work_width, a.min_range, a.num_disparities, a.max_range, a.ground_band,
                                 a.label_range, a.max_height)
        self.processor = EyeProcessor(vehicle=a.vehicle, overrides=overrides, on_new_rig=self._say_rig)
        self._no_ground = False
        self.poses = PoseHistory()
        self.hazards: list[tuple[float, float, float]] = []  # (stamp, x, y)
        self._lock = threading.Lock()
        self._pending = None
        self._refusing = False  # not mapping while the clocks disagree (_clocks_agree)
        self.processed = 0
        self.cycle_ms: list[float] = []
        pair = self.args.pair
        self.pub_terrain = self.publisher(self.keys.terrain(pair), "lagr_msgs/msg/TerrainPatch")
        self.pub_trav = self.publisher(self.keys.traversability(pair), "lagr_msgs/msg/TraversabilityPatch")
        self.subscribe(self.keys.odom(), "nav_msgs/msg/Odometry", self._on_odom)
        self.subscribe(self.keys.hazard(), "lagr_msgs/msg/Hazard", self._on_hazard)
        self.video = None
        if self.args.source == "video":
            self._open_video()
        else:
            self.subscribe(self.keys.stereo(pair), "lagr_msgs/msg/StereoPair", self._on_pair)

    def _open_video(self) -> None:
        args = self.args
        if not (args.video_left and args.video_right and args.calibration):
            raise HostError("--source video needs --video-left, --video-right and --calibration")
        try:
            calibration = load_calibration(args.calibration)
            self.processor.tune(calibration.rectified)  # a calibration the eye cannot work with: refused at start
            self.video = VideoStereoSource(args.video_left, args.video_right, calibration, self.clock.now,
                                           self._on_frames, fps=args.video_fps)
        except (CalibrationError, RigError) as exc:
            raise HostError(f"{args.calibration}: {exc}" if isinstance(exc, RigError) else str(exc)) from None
        self.video.start()
        self.log.info("cameras %s and %s, calibration %s", args.video_left, args.video_right, args.calibration)

    # --- inputs ------------------------------------------------------------------

    def _on_odom(self, msg) -> None:
        pose = msg.pose.pose
        if not all(np.isfinite([pose.position.x, pose.position.y, pose.orientation.z, pose.orientation.w])):
            self.count("dropped")
            return
        self.poses.add(messages.seconds(msg.header.stamp), pose.position.x, pose.position.y, yaw_of(pose.orientation))

    def _on_hazard(self, msg) -> None:
        if not (np.isfinite(msg.position.x) and np.isfinite(msg.position.y)):
            self.count("dropped")
            return
        if msg.kind != WHEEL_SLIP:
            return  # bumper and current say something stands ahead (stereo sees it); slip says the ground is bad
        with self._lock:
            self.hazards.append((messages.seconds(msg.header.stamp), float(msg.position.x), float(msg.position.y)))
            del self.hazards[:-500]

    def _on_pair(self, msg) -> None:
        try:
            left = images.image_array(msg.left, "rgb8", self.args.image_size)
            right = images.image_array(msg.right, "rgb8", self.args.image_size)
        except images.ImageError as exc:
            self.count("bad_images")
            self._log_rarely("bad_images", "dropped stereo pair: %s", exc)
            return
        info = msg.left_info
        fx, cx, cy = float(info.p[0]), float(info.p[2]), float(info.p[6])
        baseline = float(msg.baseline_m) or (-float(msg.right_info.p[3]) / fx if fx else 0.0)
        if not (fx > 0 and baseline > 0 and np.isfinite([fx, cx, cy, baseline]).all()):
            self.count("bad_images")
            return
        cal = Calibration(left.shape[1], left.shape[0], fx, cx, cy, baseline, pose_transform(msg.left_in_base))
        self._on_frames(messages.seconds(msg.header.stamp), left, right, cal)

    def _on_frames(self, stamp: float, left, right, cal: Calibration) -> None:
        with self._lock:
            if self._pending is not None:
                self.count("frames_dropped")  # never processed: we fell behind
            self._pending = (stamp, left, right, cal)

    # --- the cycle -----------------------------------------------------------------

    def loops(self) -> list[RateLoop]:
        # A slot with no pair passes on the clock's thread without waking this one (one thread hop less
        # at each empty poll; on the sim clock the answer leaves at once): the same run, sooner.
        # Read without the lock: one reference, which the pair handler sets (on the sim clock, on that thread).
        return [RateLoop(self.args.poll_hz, self._poll, wake_if=lambda: self._pending is not None)]

    def _poll(self, _now: float) -> None:
        with self._lock:
            pending, self._pending = self._pending, None
            # The hazards known when the pair was taken: one sent since may have come or not
            # by now, as the threads fell, and a lock-step run would not repeat.
            known = [h[1:] for h in self.hazards if h[0] <= pending[0]] if pending is not None else []
        hazards = np.array(known) if known else None
        if pending is not None and not self._clocks_agree():
            self.count("clock_refused")
            return
        if pending is not None:
            with self.clock.budget(self.args.latency, self.stop_event):
                done = self._process(*pending, hazards)
            if done is not None:
                self._publish(*done)

    def _clocks_agree(self) -> bool:
        """False while this computer's clock is over the hard bound off the low-level host's: the pose looked up
        at an image's stamp would be another moment's, and every obstacle would land in the wrong place. Not yet
        measured (the first exchange is made as the host starts) and on the simulator's clock, it maps."""
        refusing = self.clock_agreement.state() == time_sync.OVER
        if refusing != self._refusing:
            self._refusing = refusing
            estimate = self.clock_agreement.offset()
            if refusing:
                self.log.error("not mapping: this computer's clock is %+.0f ms (±%.0f) off the low-level host's "
                               "(over --clock-offset-max-ms %g): at 1 rad/s an obstacle 8 m away would land %.2f m "
                               "off; synchronise the clocks (docs/deployment.md, Time on a robot with several "
                               "computers)", estimate.offset_s * 1e3, estimate.uncertainty_s * 1e3,
                               self.args.clock_offset_max_ms, 8 * abs(estimate.offset_s))
            else:
                self.log.info("the clocks agree again (%+.1f ms): mapping again",
                              estimate.offset_s * 1e3 if estimate else float("nan"))
        return not refusing

    def _say_rig(self, cal: Calibration, rig) -> None:
        """The settings the eye derived for a rig, once, when it first sees it."""
        self.log.info("rig %dx%d, %.0f px, %.3f m baseline, %.2f m up: %s", cal.width, cal.height, cal.fx,
                      cal.baseline, cal.left_in_base[2, 3], rig.describe())

    def _process(self, stamp: float, left, right, cal: Calibration, hazards) -> tuple | None:
        pose = self.poses.at(stamp)
        if pose is None:
            self.count("no_pose")
            self._log_rarely("no_pose", "skipped a pair at %.3f s: no pose near its stamp", stamp)
            return None
        start = time.perf_counter()
        try:
            result = self.processor.process(left, right, cal, pose, hazards)
        except RigError as exc:
            self.count("bad_calibration")
            self._log_rarely("bad_calibration", "dropped a stereo pair: %s", exc)
            return None
        self._say_ground(result.ground_points)
        self.processed += 1
        self.cycle_ms = (self.cycle_ms + [(time.perf_counter() - start) * 1e3])[-20:]
        return stamp, pose, result

    def _say_ground(self, points: int) -> None:
        """A line when the ground plane can no longer be fitted (and what stands in for it), and when it can."""
        missing = points < MIN_GROUND_POINTS
        if missing != self._no_ground:
            self._no_ground = missing
            rig = self.processor.rig
            if missing:
                self.log.warning("no ground plane: %d stereo points on the ground within %g m (%d needed); heights "
                                 "are taken above the mount as calibrated, where a 1° error in its pitch puts them "
                                 "±%.2f m off at %g m", points, rig.ground_band_m, MIN_GROUND_POINTS,
                                 rig.nominal_ground_error_m, rig.max_range_m)
            else:
                self.log.info("ground plane fitted again (%d points)", points)
        self.ground_points = points

    def _publish(self, stamp: float, pose, result: EyeResult) -> None:
        robot = messages.default("geometry_msgs/msg/Pose")
        robot.position.x, robot.position.y = pose[0], pose[1]
        robot.orientation.z, robot.orientation.w = np.sin(pose[2] / 2), np.cos(pose[2] / 2)
        t, c = result.terrain, result.traversability
        self.pub_terrain.put(messages.default(
            "lagr_msgs/msg/TerrainPatch", header=messages.header(stamp, "map"), pair=self.args.pair,
            resolution=self.processor.params.terrain.resolution, robot_pose=robot, x=t.x, y=t.y, height=t.height,
            confidence=t.confidence, kind=t.kind))
        self.pub_trav.put(messages.default(
            "lagr_msgs/msg/TraversabilityPatch", header=messages.header(stamp, "map"), pair=self.args.pair,
            resolution=self.processor.params.colour_resolution, robot_pose=robot, x=c.x, y=c.y, cost=c.cost,
            confidence=c.confidence))

    def teardown(self) -> None:
        if getattr(self, "video", None) is not None:
            self.video.close()

    def on_clock_jump(self, old: float, new: float) -> None:
        super().on_clock_jump(old, new)
        self.poses.clear()
        with self._lock:
            self._pending = None

    def status_values(self) -> dict[str, object]:
        values: dict[str, object] = {"pairs_processed": getattr(self, "processed", 0), "source": self.args.source,
                                     "mapping": not getattr(self, "_refusing", False)}
        if getattr(self, "video", None) is not None:
            values["video_pairs_read"] = self.video.read
            values["video_pairs_dropped"] = self.video.dropped
        if getattr(self, "cycle_ms", None):
            values["cycle_ms_median"] = float(np.median(self.cycle_ms))
        if getattr(self, "processor", None) is not None:
            values["colour_updates"] = int(self.processor.model.updates)
            values["hazards_known"] = len(self.hazards)
            if self.processor.rig is not None:
                rig = self.processor.rig
                values.update(rig.status())
                fitted = not self._no_ground
                values["ground_plane"] = "fitted" if fitted else "nominal"
                values["ground_points"] = int(getattr(self, "ground_points", 0))
                values["ground_uncertainty_m"] = 0.0 if fitted else rig.nominal_ground_error_m
        return values


def main(argv: Sequence[str] | None = None) -> int:
    return Eye.main(argv)
