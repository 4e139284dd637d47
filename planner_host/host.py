"""The planning host process (``python -m planner_host``): the LAGR planning computer.

Mapper, planner, arbiter and feedback in one process on one Zenoh session,
talking through the same keys they would use as separate processes:

- the **mapper** takes terrain and traversability patches from both eyes
  and hazards from the low-level host, and publishes changed cells on
  ``<ns>/planner/map/update`` and the combined map (``nav_msgs/OccupancyGrid``)
  on ``<ns>/planner/map`` at 1 Hz and on request (a queryable); it saves
  the map every few seconds and restores it on start;
- the **planner** (D* Lite, optimistic circle) repairs its path from the
  changed cells and the robot's motion; ``nav_msgs/Path`` on
  ``<ns>/planner/path``; the goal from ``<ns>/goal`` or ``--goal X,Y``;
- the **arbiter** runs the controllers of the ``--control`` mode
  (``planner_host/modes.py``) at 10 Hz in the system clock, publishes every controller's votes and vetoes on
  ``<ns>/planner/votes`` and the command on ``<ns>/planner/cmd``;
- the **feedback** part (in a mode with feedback) turns a vetoed plan direction
  into a point in the map, published on ``<ns>/planner/feedback``.
"""

from __future__ import annotations

import argparse
import math
import os
import threading
import time
from collections import deque
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import yaml
import zenoh

from lagr.hosting.argtypes import float_tuple, positive
from lagr.hosting.host import Host, HostError
from lagr.timing.clock import RateLoop
from lagr.vehicle.vehicle_profile import add_vehicle_argument
from lagr.wire import messages
from planner_host import controllers
from planner_host.arbiter import Arbiter, Decision, Feedback
from planner_host.controllers import ACTIONS, Context
from planner_host.dstar import warm_up
from planner_host.gridmap import GridSpec
from planner_host.mapper import LETHAL, T_FAR, T_OBSTACLE, Mapper, MapperParams
from planner_host.modes import DEFAULT_MODE, MODES, help_text
from planner_host.planner import GridPlanner

LOCAL_RADIUS_M = 4.0
LOOKAHEAD_M = 1.2
GOAL_TOLERANCE_M = 0.5
# no terrain from any eye for this long (4 pairs a second from each, so 8 missed): stop rather than drive blind
BLIND_AFTER_S = 1.0
LAG_WINDOW = 200  # the last commands the reaction time is taken over
# The cycle runs one simulator tick (10 ms) after the whole tenth, when the pose, the eyes' patches
# and the hazards the other hosts sent at that tenth have all arrived. On the tenth itself, a cycle
# used them or not as the threads fell, and lock-step runs were not repeatable.
CYCLE_OFFSET_S = 0.01


def point(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in metres, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f"expected finite X,Y, got {text!r}")
    return x, y


def evidence_limit(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 100:
        raise argparse.ArgumentTypeError(f"--map-evidence must be a whole number of looks from 0 to 100, got {text!r}")
    if 0 < value < MapperParams.evidence_confirm:
        raise argparse.ArgumentTypeError(f"--map-evidence {value} is below the {MapperParams.evidence_confirm} looks "
                                         "that confirm an obstacle; use 0 for newest-wins")
    return value


def area(text: str) -> tuple[float, float, float, float]:
    xmin, ymin, xmax, ymax = float_tuple(4, "--area")(text)
    if not (xmin < xmax and ymin < ymax):
        raise argparse.ArgumentTypeError(f"--area must be XMIN,YMIN,XMAX,YMAX with min < max, got {text!r}")
    return xmin, ymin, xmax, ymax


class PlannerHost(Host):
    """The LAGR planning computer: mapper, planner, arbiter and feedback."""

    name = "planner"

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--control", dest="control_mode", choices=MODES, default=DEFAULT_MODE,
                            help=f"control mode (default {DEFAULT_MODE}): {help_text()}")
        add_vehicle_argument(parser)
        parser.add_argument("--goal", type=point, metavar="X,Y", help="goal in map (default: from <ns>/goal)")
        parser.add_argument("--map-size", type=positive, default=200.0, metavar="M",
                            help="side of the square global map around the origin, metres (default 200)")
        parser.add_argument("--map-file", metavar="FILE",
                            help="where the map is saved and restored (default ~/.cache/lagr/<ns>/map.npz)")
        parser.add_argument("--area", type=area, metavar="XMIN,YMIN,XMAX,YMAX",
                            help="operating area in map: no plan leaves it (default: the whole map)")
        parser.add_argument("--map-evidence", type=evidence_limit, default=MapperParams.evidence_limit, metavar="N",
                            help="the planner's stereo cells weigh up to N looks (e.g. 3); 0 (the default) is "
                                 "the paper's rule, the newest look wins (see docs/planner.md)")
        parser.add_argument("--fresh-map", action="store_true", help="do not restore a saved map")
        parser.add_argument("--save-every", type=positive, default=5.0, metavar="S", help="map save period, s")
        parser.add_argument("--rate", type=positive, default=10.0, help="arbiter rate, Hz (default 10)")
        parser.add_argument("--max-speed", type=positive, default=0.8, help="forward speed limit, m/s (default 0.8)")
        parser.add_argument("--controllers", metavar="FILE",
                            help="YAML of controller weights and parameters, e.g. {follow-plan: {weight: 1.0}, "
                                 "veto-stereo: {margin_m: 0.15}} (see docs/planner.md)")

    def setup(self) -> None:
        args = self.args
        if not 10.0 <= args.map_size <= 2000.0:
            raise HostError(f"--map-size {args.map_size:g} m is outside 10 .. 2000 m")
        self.mode = MODES[args.control_mode]
        t0 = time.monotonic()
        warm_up()  # before "started": in lock-step the simulator waits for us, free-running it would not
        self.log.info("planner kernels ready in %.1f s", time.monotonic() - t0)
        self.grid = GridSpec.centred(args.map_size)
        self.mapper = Mapper(self.grid, MapperParams(evidence_limit=args.map_evidence))
        self.map_file = Path(args.map_file) if args.map_file else \
            Path(os.path.expanduser(f"~/.cache/lagr/{self.keys.ns.replace('/', '_')}/map.npz"))
        if not args.fresh_map and self.map_file.exists():
            if self.mapper.load(self.map_file):
                known = int((self.mapper.cost != 255).sum())
                self.log.info("restored the map from %s (%d known cells)", self.map_file, known)
            else:
                self.log.warning("could not restore %s (other grid or damaged); starting a fresh map", self.map_file)
        vehicle = self.vehicle = args.vehicle
        inflation = self.mode.inflation_m(vehicle)
        self.planner = GridPlanner(self.grid, self.mapper.cost, inflation, area=args.area,
                                   standing_m=vehicle.optimistic_radius_m)
        self.arbiter = Arbiter(self.mode.build_controllers(self._controller_settings(), vehicle))
        self.arbiter.drive.max_speed = min(args.max_speed, vehicle.top_speed_mps)
        self.feedback = Feedback(vehicle=vehicle) if self.mode.feedback else None
        self.lock = threading.RLock()
        self.pose: tuple[float, float, float] | None = None
        self.goal: tuple[float, float] | None = args.goal
        self.path: np.ndarray | None = None
        self.no_path = False
        self.at_goal = False
        self.last_terrain_at: float | None = None  # on this host's clock: the last terrain patch, or the first cycle
        self.blind = False
        self.newest_terrain_stamp: float | None = None  # the exposure time of the newest pair mapped
        self._lag_counted_stamp: float | None = None
        self.lags_s: deque[float] = deque(maxlen=LAG_WINDOW)
        self._announced_goal: tuple[float, float] | None = None
        self.last_decision: Decision | None = None
        self.counts = {"feedback_points": 0, "replans": 0}
        self._last_map, self._last_save, self._last_path_pub = 0.0, time.monotonic(), -math.inf
        k = self.keys
        self.pub_update = self.publisher(k.map_update(), "lagr_msgs/msg/MapUpdate")
        self.pub_map = self.publisher(k.map(), "nav_msgs/msg/OccupancyGrid")
        self.pub_path = self.publisher(k.path(), "nav_msgs/msg/Path")
        self.pub_votes = self.publisher(k.votes(), "lagr_msgs/msg/Votes")
        self.pub_feedback = self.publisher(k.feedback(), "lagr_msgs/msg/FeedbackPoint")
        self.pub_cmd = self.publisher(k.cmd(), "geometry_msgs/msg/TwistStamped")
        for pair in ("left", "right"):
            self.subscribe(k.terrain(pair), "lagr_msgs/msg/TerrainPatch", self._on_terrain)
            self.subscribe(k.traversability(pair), "lagr_msgs/msg/TraversabilityPatch", self._on_colour)
        self.subscribe(k.hazard(), "lagr_msgs/msg/Hazard", self._on_hazard)
        self.subscribe(k.odom(), "nav_msgs/msg/Odometry", self._on_odom)
        self.subscribe(k.goal(), "geometry_msgs/msg/PoseStamped", self._on_goal)
        self._declared.append(self.session.declare_queryable(k.map(), self._on_map_query))
        self.planner.update(*np.nonzero(self.mapper.cost.T != 255))  # a restored map counts from the start
        self.log.info("mode %s, vehicle %s, %g m map, planner inflation %.2f m", self.mode.name, vehicle.name,
                      args.map_size, inflation)

    def _controller_settings(self) -> dict:
        if not self.args.controllers:
            return {}
        try:
            data = yaml.safe_load(Path(self.args.controllers).read_text()) or {}
        except OSError as exc:
            raise HostError(f"{self.args.controllers}: cannot read: {exc.strerror}") from None
        except yaml.YAMLError as exc:
            raise HostError(f"{self.args.controllers}: YAML syntax error: {exc}") from None
        if not isinstance(data, dict):
            raise HostError(f"{self.args.controllers}: must map controller names to parameters")
        try:
            controllers.check_settings(data)
        except ValueError as exc:
            raise HostError(f"{self.args.controllers}: {exc}") from None
        return data

    # --- inputs ------------------------------------------------------------------

    def _changed(self, ix: np.ndarray, iy: np.ndarray, stamp: float) -> None:
        if len(ix) == 0:
            return
        with self.lock:
            self.planner.update(ix, iy)
        self.pub_update.put(messages.default(
            "lagr_msgs/msg/MapUpdate", header=messages.header(stamp, "map"), resolution=self.grid.resolution,
            origin_x=self.grid.origin_x, origin_y=self.grid.origin_y, ix=ix.astype(np.int32),
            iy=iy.astype(np.int32), cost=self.mapper.cost[iy, ix]))

    def _on_terrain(self, msg) -> None:
        n = len(msg.x)
        if not (len(msg.y) == len(msg.kind) == len(msg.height) == len(msg.confidence) == n):
            self.count("malformed")
            return
        stamp = messages.seconds(msg.header.stamp)
        self.last_terrain_at = self.clock.now()
        self.newest_terrain_stamp = max(stamp, self.newest_terrain_stamp or stamp)
        self._changed(*self.mapper.add_terrain(msg.x, msg.y, msg.kind, msg.height, msg.confidence, stamp), stamp)

    def _on_colour(self, msg) -> None:
        n = len(msg.x)
        if not (len(msg.y) == len(msg.cost) == len(msg.confidence) == n):
            self.count("malformed")
            return
        stamp = messages.seconds(msg.header.stamp)
        self._changed(*self.mapper.add_colour(msg.x, msg.y, msg.cost, msg.confidence, stamp), stamp)

    def _on_hazard(self, msg) -> None:
        if not (math.isfinite(msg.position.x) and math.isfinite(msg.position.y)):
            self.count("dropped")
            return
        self._changed(*self.mapper.add_hazard(msg.position.x, msg.position.y), messages.seconds(msg.header.stamp))

    def _on_odom(self, msg) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        if not all(math.isfinite(v) for v in (p.x, p.y, yaw)):
            self.count("dropped")
            return
        self.pose = (p.x, p.y, yaw)

    def _on_goal(self, msg) -> None:
        goal = (msg.pose.position.x, msg.pose.position.y)
        if not all(math.isfinite(v) for v in goal):
            self.count("dropped")
            return
        with self.lock:
            if self.goal != goal:
                self.goal = goal
                self.planner.dstar = None  # a new goal is a new search
                self.log.info("goal (%.2f, %.2f)", *goal)

    def _on_map_query(self, query: zenoh.Query) -> None:
        msg = self._map_message()
        if msg is not None:
            query.reply(self.keys.map(), messages.encode(msg),
                        encoding=zenoh.Encoding(messages.encoding_for("nav_msgs/msg/OccupancyGrid")))

    # --- the 10 Hz cycle -------------------------------------------------------------

    def loops(self) -> list[RateLoop]:
        offset = CYCLE_OFFSET_S if CYCLE_OFFSET_S < 1.0 / self.args.rate else 0.0
        return [RateLoop(self.args.rate, self._cycle_and_housekeeping, offset=offset)]

    def _cycle_and_housekeeping(self, now: float) -> None:
        try:
            self.cycle(now)
        except ValueError as exc:  # e.g. a goal outside the map: say so, keep running
            self._log_rarely("cycle_errors", "cycle failed: %s", exc)
            self.count("cycle_errors")
        self._housekeeping(now)

    def _lag_values(self) -> dict[str, float]:
        lags = sorted(self.lags_s)
        if not lags:
            return {}
        return {"lag_ms_p50": 1e3 * lags[len(lags) // 2],
                "lag_ms_p95": 1e3 * lags[min(len(lags) - 1, int(0.95 * len(lags)))]}

    def _blind(self, now: float) -> bool:
        """True while no eye has mapped for ``BLIND_AFTER_S`` since the last patch or the first cycle (both lost,
        or both refusing as their clocks disagree with the pose's): driving on, the controllers would see no
        obstacle. The eyes map within a pair's time of the start, so a mission that sees starts as ever."""
        if self.last_terrain_at is None:
            self.last_terrain_at = now
        blind = now - self.last_terrain_at > BLIND_AFTER_S
        if blind != self.blind:
            self.blind = blind
            if blind:
                self.log.warning("no terrain from either eye for %.1f s: stopping until they map again", BLIND_AFTER_S)
                self.count("blind_stops")
            else:
                self.log.info("terrain again: driving on")
        return blind

    def cycle(self, now: float) -> None:
        pose, goal = self.pose, self.goal
        if pose is None or goal is None:
            return
        if math.hypot(goal[0] - pose[0], goal[1] - pose[1]) < GOAL_TOLERANCE_M:
            if not self.at_goal and self._announced_goal != goal:
                self.log.info("goal reached at (%.2f, %.2f)", pose[0], pose[1])
                self._announced_goal = goal
            self.at_goal = True
            self._command(now, 0.0, 0.0)
            return
        self.at_goal = False
        if self._blind(now):
            self._command(now, 0.0, 0.0)
            return
        plan_direction = None
        if self.mode.plans:
            with self.lock:
                if self.planner.dstar is None:
                    self.planner.set_goal(*goal, pose[:2])
                self.path = self.planner.plan(pose[:2])
                self.counts["replans"] += 1
            # No way left: forget, in turn, what the robot itself put in the map that can wall it in, and
            # plan again after each (the first that leaves a way ends it).
            for forget in (self._forget_feedback, self._forget_hazards_near):
                if self.path is not None:
                    break
                forgotten = forget(pose)
                if forgotten is not None:
                    counter, warning, changed = forgotten
                    self.log.warning(warning)
                    self.count(counter)
                    self._changed(*changed, now)
                    with self.lock:
                        self.path = self.planner.plan(pose[:2])
            if self.path is None:
                if not self.no_path:
                    self.log.warning("no path to the goal (%.1f, %.1f) exists in the map", *goal)
                self.no_path = True
            else:
                self.no_path = False
                plan_direction = self._direction_along(pose, self.path)
        goal_direction = math.remainder(math.atan2(goal[1] - pose[1], goal[0] - pose[0]) - pose[2], 2 * math.pi)
        (stereo, stereo_age), (colour, colour_age) = self._local_obstacles(pose, now)
        decision = self.arbiter.decide(Context(pose, stereo, colour, plan_direction, goal_direction,
                                               stereo_age, colour_age))
        if self.mode.plans and self.path is None:
            decision.v, decision.omega = 0.0, 0.0  # no path: stand still and look, do not wander
        if decision.reversing:
            self.count("reversing_cycles")
        self.last_decision = decision
        self._command(now, decision.v, decision.omega)
        self._publish_votes(now, decision, plan_direction)
        if self.feedback is not None and decision.plan_vetoed:  # the only cycles feedback can mark
            # Colour vetoes too: a plan held up by veto-colour alone, with no stereo obstacle near it,
            # got no point, and the planner (to which colour is only dear) kept it for good
            # (random_cul_de_sac_2: 45 s at a log wall's end, docs/results.md).
            obstacles_map = self._to_map(pose, np.concatenate([stereo, colour]))
            spot = self.feedback.point(now, decision, pose, self.path, obstacles_map)
            if spot is not None:
                self._changed(*self.mapper.add_feedback(*spot, self.feedback.params.radius_m), now)
                self.counts["feedback_points"] += 1
                fb = messages.default("lagr_msgs/msg/FeedbackPoint", header=messages.header(now, "map"),
                                      radius=self.feedback.params.radius_m,
                                      plan_direction=float(plan_direction or 0.0))
                fb.position.x, fb.position.y = spot
                self.pub_feedback.put(fb)

    def _forget_feedback(self, pose) -> tuple[str, str, tuple] | None:
        """Feedback points say "the real robot cannot drive the plan here"; when they leave no way at all they
        have walled the robot in, which no obstruction does: forget them (counter, warning, changed cells)."""
        if self.feedback is None or not self.mapper.feedback.any():
            return None
        warning = f"no path with {int(self.mapper.feedback.sum())} feedback cells in the map: forgetting them"
        return "feedback_cleared", warning, self.mapper.clear_feedback()

    def _forget_hazards_near(self, pose) -> tuple[str, str, tuple] | None:
        """A hazard is the robot's own report of where it stood (a slip, a bump); a ring of them round it,
        grown by the planner's circle, can wall it in where it stands, which the ground there did not: forget
        those within reach."""
        reach = self.planner.inflation_m + self.vehicle.optimistic_radius_m + self.grid.resolution
        changed = self.mapper.clear_hazards_near(pose[0], pose[1], reach)
        if not len(changed[0]):
            return None
        return "hazards_cleared", f"no path with hazards within {reach:.2f} m of the robot: forgetting them", changed

    def _direction_along(self, pose, path: np.ndarray) -> float:
        d = np.hypot(path[:, 0] - pose[0], path[:, 1] - pose[1])
        nearest = int(np.argmin(d))
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path[nearest:], axis=0).T))])
        target = path[nearest + int(np.searchsorted(along, LOOKAHEAD_M).clip(0, len(along) - 1))]
        return math.remainder(math.atan2(target[1] - pose[1], target[0] - pose[0]) - pose[2], 2 * math.pi)

    def _local_obstacles(self, pose, now: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """Stereo and colour obstacle cells near the robot, in the robot frame, each with its age (s).

        Hazards are not among them: a slip is no shape to steer round, and what the
        bumper hit is in the stereo map; hazards reach the controllers through the plan.
        """
        r = int(LOCAL_RADIUS_M / self.grid.resolution)
        cx, cy = self.grid.index(pose[0], pose[1])
        n = self.grid.cells
        x0, x1, y0, y1 = max(0, cx - r), min(n, cx + r + 1), max(0, cy - r), min(n, cy + r + 1)
        with self.mapper.lock:
            terrain = self.mapper.terrain[y0:y1, x0:x1].copy()
            colour = self.mapper.colour[y0:y1, x0:x1].copy()
            terrain_seen = self.mapper.terrain_seen[y0:y1, x0:x1].copy()
            colour_seen = self.mapper.colour_seen[y0:y1, x0:x1].copy()
        out = []
        colour_lethal = int(self.mapper.params.colour_lethal * 254)
        # far, imprecise obstacles count here: the controllers keep clear of what the planner may doubt
        for mask, seen in (((terrain == T_OBSTACLE) | (terrain == T_FAR), terrain_seen),
                           ((colour != 255) & (colour >= colour_lethal), colour_seen)):
            iy, ix = np.nonzero(mask)
            mx, my = self.grid.centre(ix + x0, iy + y0)
            dx, dy = mx - pose[0], my - pose[1]
            c, s = math.cos(pose[2]), math.sin(pose[2])
            local = np.stack([c * dx + s * dy, -s * dx + c * dy], -1)
            keep = np.hypot(local[:, 0], local[:, 1]) <= LOCAL_RADIUS_M
            out.append((local[keep], (now - seen[iy, ix].astype(np.float64))[keep]))
        return out

    @staticmethod
    def _to_map(pose, local: np.ndarray) -> np.ndarray:
        c, s = math.cos(pose[2]), math.sin(pose[2])
        return np.stack([pose[0] + c * local[:, 0] - s * local[:, 1], pose[1] + s * local[:, 0] + c * local[:, 1]],
                        -1) if len(local) else np.zeros((0, 2))

    # --- outputs -----------------------------------------------------------------

    def _command(self, now: float, v: float, omega: float) -> None:
        msg = messages.default("geometry_msgs/msg/TwistStamped", header=messages.header(now, "base_link"))
        msg.twist.linear.x, msg.twist.angular.z = float(v), float(omega)
        self.pub_cmd.put(msg)
        # The stack's reaction time: from the exposure of the newest pair whose terrain this command is
        # the first to have seen, to the command (system.lag_ms in lagr bench).
        seen = self.newest_terrain_stamp
        if seen is not None and seen != self._lag_counted_stamp:
            self._lag_counted_stamp = seen
            self.lags_s.append(now - seen)

    def _publish_votes(self, now: float, d: Decision, plan_direction: float | None) -> None:
        self.pub_votes.put(messages.default(
            "lagr_msgs/msg/Votes", header=messages.header(now, "base_link"), angles=ACTIONS.astype(np.float32),
            controllers=self.arbiter.names, votes=d.votes.astype(np.float32).reshape(-1),
            vetoes=d.vetoes.reshape(-1).astype(bool), total=d.total.astype(np.float32),
            vetoed=d.vetoed.astype(bool), chosen=d.index,
            plan_direction=float(plan_direction if plan_direction is not None else math.nan),
            plan_vetoed=bool(d.plan_vetoed)))

    def _map_message(self):
        occupancy = self.mapper.occupancy()
        if occupancy is None:
            return None
        grid, (x0, y0) = occupancy
        msg = messages.default("nav_msgs/msg/OccupancyGrid", header=messages.header(self.clock.now(), "map"),
                               data=grid.reshape(-1))
        msg.info.resolution = self.grid.resolution
        msg.info.width, msg.info.height = grid.shape[1], grid.shape[0]
        msg.info.origin.position.x = self.grid.origin_x + x0 * self.grid.resolution
        msg.info.origin.position.y = self.grid.origin_y + y0 * self.grid.resolution
        msg.info.origin.orientation.w = 1.0
        return msg

    def _publish_path(self, now: float) -> None:
        path = self.path
        poses = []
        if path is not None:
            for x, y in path[:: max(1, len(path) // 400)]:
                pose = messages.default("geometry_msgs/msg/PoseStamped", header=messages.header(now, "map"))
                pose.pose.position.x, pose.pose.position.y, pose.pose.orientation.w = float(x), float(y), 1.0
                poses.append(pose)
        self.pub_path.put(messages.default("nav_msgs/msg/Path", header=messages.header(now, "map"), poses=poses))

    def _housekeeping(self, now: float) -> None:
        wall = time.monotonic()
        if now - self._last_path_pub >= 0.5 and self.mode.plans:
            self._last_path_pub = now
            self._publish_path(now)
        if wall - self._last_map >= 1.0:
            self._last_map = wall
            msg = self._map_message()
            if msg is not None:
                self.pub_map.put(msg)
        if wall - self._last_save >= self.args.save_every:
            self._last_save = wall
            self._save()

    def _save(self) -> None:
        try:
            self.map_file.parent.mkdir(parents=True, exist_ok=True)
            self.mapper.save(self.map_file)
        except OSError as exc:
            self._log_rarely("save_errors", "could not save the map to %s: %s", self.map_file, exc)
            self.count("save_errors")

    def on_clock_jump(self, old: float, new: float) -> None:
        super().on_clock_jump(old, new)
        self._last_path_pub = -math.inf
        if self.feedback is not None:
            self.feedback._last = -math.inf

    def teardown(self) -> None:
        if getattr(self, "mapper", None) is not None:
            self._save()

    def status_values(self) -> dict[str, object]:
        if getattr(self, "mapper", None) is None:
            return {}
        d = self.last_decision
        return {
            "mode": self.mode.name,
            "blind": self.blind,
            **self._lag_values(),
            "goal_x": None if self.goal is None else float(self.goal[0]),
            "goal_y": None if self.goal is None else float(self.goal[1]),
            "no_path": bool(self.no_path),
            "at_goal": bool(self.at_goal),
            "feedback_points": int(self.counts["feedback_points"]),
            "replans": int(self.counts["replans"]),
            "fresh_searches": int(self.planner.fresh_searches),
            "known_cells": int((self.mapper.cost != 255).sum()),
            "lethal_cells": int((self.mapper.cost == LETHAL).sum()),
            "chosen_deg": None if d is None or d.index < 0 else round(math.degrees(ACTIONS[d.index])),
            "all_vetoed": bool(d is not None and d.vetoed.all()),
        }


def main(argv: Sequence[str] | None = None) -> int:
    return PlannerHost.main(argv)
