"""Watching a mission from outside the robot: outcome, figures of merit, liveness.

The launcher's :class:`MissionMonitor` is a Zenoh client like any tool. It reads
the simulator's ground truth (which no host may use), the planner's path and
feedback points and every host's status, and decides when the run is over:

* ``goal``      the robot's centre is within ``goal_tolerance_m`` of the goal;
* ``collision`` the body touched an obstacle (the simulator counts contacts);
* ``stuck``     for ``stuck_after_s`` sim seconds neither the best distance to the goal nor the planner's
  route has improved by ``progress_m``: a detour along the plan, away from the goal, shortens the route
  still to drive and is progress; loitering shortens neither, and a route's shortening counts only as far as
  the robot's own way (from where it stood at the route's best) explains it: one the planner finds shorter
  while the robot stands or rocks in place (a cell seen free) is not the robot's progress. The route is the
  planner's latest path (the robot to the goal); one longer by more than the robot's own motion explains, by
  ``new_route_m`` (the planner has chosen another way), is a new one, whose shortening counts from its own
  length;
* ``timeout``   sim time reached ``timeout_s``.

The goal is the one the planning host drives to: the world's, or one sent while the mission runs (ROS 2's
*2D Goal Pose*, the goal key), as the planner's status says (``goal_x``, ``goal_y``): a goal the planner
refused (an implausible sample, which it drops) is not the mission's either. Progress towards a new goal
counts from the moment the status named it.

It also keeps the trajectory, path length, bumper hits, the smallest
clearance between the real footprint and any obstacle, and warns (through
``emit``) when a host's status stops arriving.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import zenoh

from lagr.vehicle.vehicle_profile import VehicleProfile, load_vehicle
from lagr.wire import messages, status
from lagr.wire.keys import Keys
from sim_bridge.world import World, footprint_clearance

OUTCOMES = ("goal", "collision", "stuck", "timeout")
SILENT_AFTER_S = 3.0
COUNTERS = ("in", "out", "dropped", "malformed", "rejected", "handler_errors", "clock_ticks_missed")
POSE_ERROR_PERIOD_S = 0.2
CLEARANCE_PERIOD_S = 0.1


@dataclass
class MissionRules:
    goal: tuple[float, float]
    timeout_s: float = 300.0
    goal_tolerance_m: float = 1.0
    stuck_after_s: float = 90.0
    progress_m: float = 0.5
    new_route_m: float = 1.0
    stop_on_collision: bool = True


@dataclass
class MissionState:
    """Everything the summary and the figure need, updated as truth arrives."""

    sim_time_s: float = 0.0
    real_time_factor: float = 0.0
    x: float = math.nan
    y: float = math.nan
    yaw: float = 0.0
    goal_distance_m: float = math.inf
    path_length_m: float = 0.0
    collisions: int = 0
    bumper_hits: int = 0
    min_clearance_m: float = math.inf
    feedback_points: list[tuple[float, float]] = field(default_factory=list)
    trajectory: list[tuple[float, float, float]] = field(default_factory=list)  # (t, x, y)
    last_plan: list[tuple[float, float]] = field(default_factory=list)
    pose_errors: list[float] = field(default_factory=list)  # |low-level pose − truth|, m, 5 a second
    planner_state: str = "starting"
    outcome: str | None = None


class MissionMonitor:
    """See the module docstring. Call :meth:`close` when done."""

    def __init__(self, session: zenoh.Session, keys: Keys, world: World, rules: MissionRules,
                 emit: Callable[[str], None] = print,
                 vehicle: VehicleProfile | None = None, odom_in_sim_time: bool = True) -> None:
        self.session = session
        # False when the hosts read their system clocks (lagr up --clock wall): the odometry is then paired
        # with the truth by arrival, not by stamp
        self.odom_in_sim_time = odom_in_sim_time
        self.vehicle = vehicle or load_vehicle()
        self.keys = keys
        self.world = world
        self.rules = rules
        self.emit = emit
        self.state = MissionState()
        self.finished = threading.Event()
        self.lock = threading.Lock()
        self.malformed = 0
        self._best = math.inf
        self._best_at = 0.0
        self._best_route = math.inf  # the shortest route still to drive, on the current route
        self._best_route_at = 0.0
        self._last_route: tuple[float, float, float] | None = None  # (length, robot x, y) at the last path
        self._best_route_pose = (math.nan, math.nan)  # where the robot stood when the route was at its best
        self._last_bumper = False
        self._last_clearance_t = -math.inf
        # a host is watched from its first status on: one still starting (the planner compiling its kernels)
        # has not stopped answering, and one that never starts is the launcher's start timeout's to report
        self._last_status: dict[str, float] = {}
        self._silent: set[str] = set()
        self.host_counters: dict[str, dict[str, int]] = {}  # the last status of each host
        self.clock_offsets_ms: dict[str, float] = {}  # each host's last reported clock offset (system clocks)
        self.worst_clock_offsets_ms: dict[str, float] = {}  # and the largest settled one over the run
        self.planner_lag_ms: dict[str, float] = {}  # a pair's exposure to the first command that saw it
        self._started = time.monotonic()
        self._first_truth: tuple[float, float] | None = None  # (wall, sim) of the first truth message
        self._last_truth_wall = 0.0
        self._subs = [
            session.declare_subscriber(keys.truth("state"), self._decoded("lagr_msgs/msg/SimTruth", self._on_truth)),
            session.declare_subscriber(keys.path(), self._decoded("nav_msgs/msg/Path", self._on_path)),
            session.declare_subscriber(keys.feedback(), self._decoded("lagr_msgs/msg/FeedbackPoint",
                                                                       self._on_feedback)),
            session.declare_subscriber(keys.status_all(), self._on_status),
            session.declare_subscriber(keys.odom(), self._decoded("nav_msgs/msg/Odometry", self._on_odom)),
        ]
        self._last_pose_error_t = -math.inf

    # --- inputs ------------------------------------------------------------

    def _decoded(self, typename: str, handler: Callable) -> Callable[[zenoh.Sample], None]:
        def on_sample(sample: zenoh.Sample) -> None:
            try:
                msg = messages.decode_sample(sample.payload.to_bytes(), str(sample.encoding), typename)
            except messages.DecodeError:
                self.malformed += 1
                return
            self._take(handler, msg)

        return on_sample

    def _take(self, handler: Callable, msg) -> None:
        """Hand a decoded sample to its handler, until the mission is decided."""
        with self.lock:
            # The mission ended at the sample that decided it. Stopping the hosts takes wall time,
            # and whatever truth, pose, plan or feedback still comes meanwhile depends on how busy
            # the machine is.
            if self.state.outcome is None:
                handler(msg)

    def _on_truth(self, m) -> None:
        s, r = self.state, self.rules
        t = messages.seconds(m.header.stamp)
        if t + 1e-6 < s.sim_time_s:
            self.emit(f"{'launcher':<9}| sim time went back from {s.sim_time_s:.1f} to {t:.1f} s "
                      "(the simulator restarted); the mission goes on from there")
            self._best_at = self._best_route_at = t
        if not math.isnan(s.x):
            s.path_length_m += math.hypot(m.x - s.x, m.y - s.y)
        wall = time.monotonic()
        if self._first_truth is None:
            self._first_truth = (wall, t)
        self._last_truth_wall = wall
        s.sim_time_s, s.x, s.y, s.yaw = t, m.x, m.y, m.yaw
        s.real_time_factor = m.real_time_factor
        s.trajectory.append((t, m.x, m.y))
        s.collisions = max(s.collisions, int(m.collisions))
        if m.bumper and not self._last_bumper:
            s.bumper_hits += 1
        self._last_bumper = bool(m.bumper)
        if t - self._last_clearance_t >= CLEARANCE_PERIOD_S or m.in_contact:
            self._last_clearance_t = t
            s.min_clearance_m = min(s.min_clearance_m, 0.0 if m.in_contact else
                                    max(0.0, footprint_clearance(self.world, m.x, m.y, m.yaw, self.vehicle)))
        s.goal_distance_m = math.hypot(r.goal[0] - m.x, r.goal[1] - m.y)
        if s.goal_distance_m < self._best - r.progress_m:
            self._best, self._best_at = s.goal_distance_m, t
        if s.outcome is None:
            if s.goal_distance_m <= r.goal_tolerance_m:
                self._finish("goal")
            elif s.collisions > 0 and r.stop_on_collision:
                self._finish("collision")
            elif t - max(self._best_at, self._best_route_at) >= r.stuck_after_s:
                self._finish("stuck")
            elif t >= r.timeout_s:
                self._finish("timeout")

    def _on_odom(self, m) -> None:
        """How far the robot's own pose estimate is from the truth (what its map is drawn with)."""
        s = self.state
        t = messages.seconds(m.header.stamp) if self.odom_in_sim_time else time.monotonic()
        if t < self._last_pose_error_t:  # the clock went back (a replay restarted)
            self._last_pose_error_t = -math.inf
        too_far = self.odom_in_sim_time and abs(t - s.sim_time_s) > 0.05
        if math.isnan(s.x) or t - self._last_pose_error_t < POSE_ERROR_PERIOD_S or too_far:
            return
        self._last_pose_error_t = t
        p = m.pose.pose.position
        s.pose_errors.append(math.hypot(p.x - s.x, p.y - s.y))

    def _on_path(self, m) -> None:
        plan = [(p.pose.position.x, p.pose.position.y) for p in m.poses]
        self.state.last_plan = plan
        if len(plan) < 2:
            return
        route = sum(math.hypot(x1 - x0, y1 - y0) for (x0, y0), (x1, y1) in zip(plan, plan[1:], strict=False))
        s, r = self.state, self.rules
        last = self._last_route
        self._last_route = (route, s.x, s.y)
        if last is not None and not math.isnan(s.x):
            moved = math.hypot(s.x - last[1], s.y - last[2]) if not math.isnan(last[1]) else 0.0
            # Longer by more than the robot's own motion explains (backing away along the same route
            # lengthens it by as much as it moved): the planner has chosen another way.
            if route > last[0] + moved + r.new_route_m:
                self._best_route, self._best_route_pose = route, (s.x, s.y)  # progress counts from here
                return
        if route < self._best_route - r.progress_m:
            # Progress only as far as the robot's own way from where it stood at the route's best explains
            # the shortening: a route the planner found shorter while the robot stood or rocked in place
            # (a cell seen free) is the map's doing, and counts from here on.
            x0, y0 = self._best_route_pose
            driven = math.hypot(s.x - x0, s.y - y0) if not math.isnan(x0) else 0.0
            if min(self._best_route - route, driven) >= r.progress_m:
                self._best_route_at = s.sim_time_s
            self._best_route, self._best_route_pose = route, (s.x, s.y)

    def _adopt_goal(self, goal: tuple[float, float]) -> None:
        """Judge the mission against ``goal`` from now on (call under the lock); progress counts afresh."""
        if math.hypot(goal[0] - self.rules.goal[0], goal[1] - self.rules.goal[1]) < 0.01:
            return
        s = self.state
        self.rules.goal = (float(goal[0]), float(goal[1]))
        self._best, self._best_at = math.inf, s.sim_time_s
        self._best_route, self._best_route_at, self._last_route = math.inf, s.sim_time_s, None
        self.emit(f"{'launcher':<9}| the goal is now ({goal[0]:.2f}, {goal[1]:.2f}): the mission is judged "
                  "against it")

    def _on_feedback(self, m) -> None:
        self.state.feedback_points.append((m.position.x, m.position.y))

    def _on_status(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        host = self.keys.host_from_status(key)
        with self.lock:
            self._last_status[host] = time.monotonic()
            if host in self._silent:
                self._silent.discard(host)
                self.emit(f"{'launcher':<9}| {host} is answering again")
        try:
            got = status.from_message(messages.decode_sample(sample.payload.to_bytes(), str(sample.encoding),
                                                             status.ARRAY))
        except (messages.DecodeError, status.StatusError):
            self.malformed += 1
            return
        fields = got.fields
        with self.lock:
            self.host_counters[host] = {k: got.counters[k] for k in COUNTERS if k in got.counters}
            offset = fields.get("clock_offset_ms")  # hosts on the system clock: how far off the low-level host's
            if isinstance(offset, float) and math.isfinite(offset):
                self.clock_offsets_ms[host] = offset
                if fields.get("clock_offset_settled", True):  # a wide first estimate is not the worst
                    self.worst_clock_offsets_ms[host] = max(self.worst_clock_offsets_ms.get(host, 0.0), abs(offset))
            if host == "planner":
                if self.state.outcome is None and isinstance(fields.get("goal_x"), float) \
                        and isinstance(fields.get("goal_y"), float):
                    self._adopt_goal((fields["goal_x"], fields["goal_y"]))  # the goal the planner drives to
                self.state.planner_state = planner_state(fields)
                self.planner_lag_ms = {q: fields[f"lag_ms_{q}"] for q in ("p50", "p95")
                                       if f"lag_ms_{q}" in fields} or self.planner_lag_ms

    def _finish(self, outcome: str) -> None:
        self.state.outcome = outcome
        self.finished.set()

    # --- for the launcher --------------------------------------------------

    def check_liveness(self) -> list[str]:
        """Hosts whose status stopped arriving (each warned about once)."""
        now = time.monotonic()
        newly = []
        with self.lock:
            for host, last in self._last_status.items():
                if now - last > SILENT_AFTER_S and host not in self._silent:
                    self._silent.add(host)
                    newly.append(host)
        for host in newly:
            silent_s = now - self._last_status[host]
            self.emit(f"{'launcher':<9}| WARNING: {host} stopped answering (no status for {silent_s:.0f} s)")
        return newly

    def progress_line(self) -> str:
        with self.lock:
            s = self.state
            distance = "?" if math.isinf(s.goal_distance_m) else f"{s.goal_distance_m:5.1f} m"
            clock = ""
            if self.clock_offsets_ms:
                host, offset = max(self.clock_offsets_ms.items(), key=lambda item: abs(item[1]))
                clock = f"  clock {offset:+.0f} ms ({host})"
            return (f"sim {s.sim_time_s:6.1f} s  rtf {s.real_time_factor:4.2f}  to goal {distance}  "
                    f"collisions {s.collisions}  feedback {len(s.feedback_points)}  {s.planner_state}{clock}")

    def summary(self, world: str, mode: str, seed: int, wall_time_s: float) -> dict:
        with self.lock:
            s = self.state
            return {
                "world": world,
                "mode": mode,
                "seed": seed,
                "outcome": s.outcome or "timeout",
                "sim_time_s": round(s.sim_time_s, 3),
                "wall_time_s": round(wall_time_s, 3),
                "path_length_m": round(s.path_length_m, 3),
                "collisions": s.collisions,
                "bumper_hits": s.bumper_hits,
                "feedback_points": len(s.feedback_points),
                "min_clearance_m": None if math.isinf(s.min_clearance_m) else round(s.min_clearance_m, 3),
                "goal": list(self.rules.goal),
                "goal_distance_m": None if math.isinf(s.goal_distance_m) else round(s.goal_distance_m, 3),
                "real_time_factor": round(self.mean_real_time_factor(), 3),
                "pose_error_m": None if not s.pose_errors else {
                    "median": round(float(np.median(s.pose_errors)), 3), "max": round(max(s.pose_errors), 3)},
                "host_counters": {h: dict(c) for h, c in sorted(self.host_counters.items())},
                "clock_offset_ms": {h: round(v, 2) for h, v in sorted(self.worst_clock_offsets_ms.items())},
                "lag_ms": dict(self.planner_lag_ms),
            }

    def mean_real_time_factor(self) -> float:
        """Sim seconds per wall second while the simulation ran (start-up not counted)."""
        if self._first_truth is None or self._last_truth_wall <= self._first_truth[0]:
            return 0.0
        return (self.state.sim_time_s - self._first_truth[1]) / (self._last_truth_wall - self._first_truth[0])

    def trajectory(self) -> np.ndarray:
        with self.lock:
            return np.array(self.state.trajectory, float).reshape(-1, 3)

    def close(self) -> None:
        for sub in self._subs:
            try:
                sub.undeclare()
            except Exception:
                pass
        self._subs.clear()


def planner_state(fields: dict) -> str:
    """A word for what the planning host is doing, from its typed status fields."""
    if fields.get("at_goal"):
        return "at goal"
    if fields.get("blind"):
        return "waiting: no terrain"
    if fields.get("no_path"):
        return "no path"
    if fields.get("all_vetoed"):
        return "all vetoed"
    chosen = fields.get("chosen_deg")
    return "driving" if chosen is None else f"driving {chosen}°"
