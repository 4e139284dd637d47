"""``lagr up``: the whole robot as separate processes, one mission, one command.

Starts the simulator, the low-level host, both eyes and the planning host as
separate OS processes (each its own Zenoh session; the simulator is the
network's router unless ``--own-router``, ``--secure`` or ``--netns`` asks
for a router process of its own, as on the robot), keeps
them running (a crashed host is restarted with back-off), watches the run from
outside through ground truth, and ends it at the goal, the first collision,
when the robot is stuck, or at the timeout. Then it stops everything, writes
the summary JSON and the run's figure, and exits with the outcome's code.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path

import zenoh

from deploy import port_in_use
from deploy.console import Console
from deploy.mission import MissionMonitor, MissionRules
from deploy.mission_figure import mission_figure
from deploy.netns import NetnsError, NetnsLab, unavailable_reason
from deploy.processes import Child, ProcessStartError, python_module
from deploy.security import identity_for, make_all
from deploy.supervisor import HostSpec, Supervisor
from deploy.topology import ROBOT_HOSTS, MissionOptions, host_specs, ros2_bridge_spec
from lagr.hosting.argtypes import bounded, non_negative_int, positive
from lagr.hosting.netutil import free_port, tcp_endpoint
from lagr.hosting.session import RouterUnreachable, SessionOptions, open_session
from lagr.hosting.signals import stop_on_signals
from lagr.vehicle.vehicle_profile import add_vehicle_argument
from lagr.wire.keys import Keys
from planner_host.modes import DEFAULT_MODE, MODES, help_text
from sim_bridge.world import WorldError, load_world, resolve_world_path

LAB_MEMBERS = ("launcher", "router", *ROBOT_HOSTS)
EXIT_CODES = {"goal": 0, "collision": 10, "stuck": 11, "timeout": 12}
EXIT_INTERRUPTED = 130
EXIT_START_FAILED = 4
EXIT_USAGE = 2
START_TIMEOUT_S = 180.0
SIM_START_TIMEOUT_S = 60.0  # the simulator as router: its session is open and its world loaded
STALL_AFTER_S = 60.0  # wall seconds without sim time advancing


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="lagr up",
        description="Run the whole robot (simulator, which is also the Zenoh router, low-level host, two eyes, "
                    "planning host) as separate processes over Zenoh for one mission, then print and save its summary.",
        epilog="Exit codes: 0 goal, 10 collision, 11 stuck, 12 timeout, 130 interrupted, "
               "4 a host failed to start, 2 bad arguments.",
    )
    p.add_argument("--world", default="cul_de_sac", help="shipped world name or path to a world YAML "
                   "(default cul_de_sac)")
    p.add_argument("--mode", choices=MODES, default=DEFAULT_MODE,
                   help=f"control mode (default {DEFAULT_MODE}): {help_text()}")
    add_vehicle_argument(p)
    p.add_argument("--rtf", type=positive, default=None, metavar="X",
                   help="free-run the simulator at X times real time instead of lock-step (the default: sim time "
                        "waits for every host each tick, the same run on any load)")
    p.add_argument("--clock", choices=("sim", "wall"), default="sim",
                   help="sim: every host follows the simulator's clock (default); wall: each host reads its own "
                        "system clock, as on a robot of several computers (free-running at --rtf 1)")
    p.add_argument("--clock-shift", action="append", default=[], type=clock_shift, metavar="HOST=MS[:S]",
                   help="for tests and debugging, with --clock wall: HOST's system clock reads MS ahead (for its "
                        "first S seconds only, if given); repeatable")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the simulator's noise (default 0)")
    p.add_argument("--timeout", type=positive, default=300.0, metavar="SIM_SECONDS",
                   help="end the run after this much sim time (default 300)")
    p.add_argument("--stuck-after", type=positive, default=90.0, metavar="SIM_SECONDS",
                   help="stuck when neither the best distance to the goal nor the planner's route still to "
                        "drive has shortened by 0.5 m for this long (default 90)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="run directory for map, summary and figure (default runs/WORLD-MODE-TIME)")
    p.add_argument("--summary", type=Path, default=None, metavar="FILE.json",
                   help="summary JSON (default DIR/summary.json)")
    p.add_argument("--figure", type=Path, default=None, metavar="FILE.png", help="run figure (default DIR/figure.png)")
    p.add_argument("--record", type=Path, default=None, metavar="FILE.mcap",
                   help="record every message of the run to MCAP (sim time as log time)")
    p.add_argument("--record-exclude", action="append", default=[], metavar="EXPR",
                   help="leave these keys out of the recording (repeatable), e.g. the camera streams NS/sim/camera/**")
    p.add_argument("--router", default=None, metavar="ENDPOINT",
                   help="where the launcher's router listens (default tcp/127.0.0.1:7447; 'auto' picks a free port)")
    p.add_argument("--connect", default=None, metavar="ENDPOINT",
                   help="join the Zenoh router already listening at ENDPOINT (for example a ROS 2 machine's "
                        "rmw_zenohd) instead of starting one")
    p.add_argument("--ros2", action="store_true",
                   help="also start `lagr ros2`: the robot as a ROS 2 node on the same router (docs/ros2.md)")
    p.add_argument("--ros-domain-id", type=bounded(0, 232, integer=True), default=None, metavar="N",
                   help="the ROS 2 node's domain with --ros2 (default: $ROS_DOMAIN_ID or 0)")
    p.add_argument("--own-router", action="store_true",
                   help="run the Zenoh router as a process of its own (`lagr router`), as on the robot; by default "
                        "the simulator is the router, which takes a hop out of every message and lock-step answer "
                        "(--secure and --netns always run their own)")
    p.add_argument("--ns", default=None, help="key namespace (default lagr)")
    p.add_argument("--quiet", action="store_true", help="no host logs or progress line; just the summary")
    p.add_argument("--log-level", default="INFO", help="hosts' logging level (default INFO)")
    p.add_argument("--no-restart", action="store_true", help="do not restart hosts that exit")
    p.add_argument("--netns", action="store_true",
                   help="give every host its own network namespace on a private bridge (needs root; "
                        "hosts talk over real interfaces on 10.77.0.0/24)")
    p.add_argument("--secure", action="store_true",
                   help="mTLS and access control: make a CA and host certificates in DIR/tls and run every "
                        "session over TLS with the router's access-control list (see lagr certs)")
    p.add_argument("--lab-prefix", default=None, help=argparse.SUPPRESS)  # set by --netns for the inner run
    return p


def clock_shift(text: str) -> tuple[str, list[str]]:
    """``HOST=MS[:S]`` as (host, its options): an argparse type."""
    host, _, value = text.partition("=")
    shift, _, seconds = value.partition(":")
    if host not in ROBOT_HOSTS:
        raise argparse.ArgumentTypeError(f"{text!r}: HOST is one of {', '.join(ROBOT_HOSTS)}")
    try:
        args = ["--clock-shift-ms", f"{float(shift):g}"] + (["--clock-shift-for", f"{float(seconds):g}"]
                                                          if seconds else [])
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected HOST=MS or HOST=MS:S with numbers") from None
    return host, args


class PortInUse(RuntimeError):
    """The launcher's router endpoint is taken; the message says by what and what to do."""


class Launch:
    """One ``lagr up`` run; see the module docstring."""

    def __init__(self, args: argparse.Namespace, console: Console) -> None:
        self.args = args
        self.console = console
        self.world_path = resolve_world_path(args.world)
        self.world = load_world(args.world, args.vehicle)
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
        self.out = args.out or Path("runs") / f"{self.world.name}-{args.mode}-{stamp}"
        if args.record is not None and (args.record.suffix != ".mcap" or not args.record.parent.is_dir()):
            raise OSError(f"--record {args.record}: needs a .mcap file in an existing directory")
        self.summary_path = args.summary or self.out / "summary.json"
        self.figure_path = args.figure or self.out / "figure.png"
        self.map_file = self.out / "map.npz"
        self.lab = NetnsLab(LAB_MEMBERS, prefix=args.lab_prefix) if args.lab_prefix else None
        router = args.connect or args.router or tcp_endpoint(7447)
        self.router = tcp_endpoint(free_port()) if router == "auto" else router
        self.joined = args.connect is not None  # a router that is already there: start none
        if self.lab is not None:
            self.router = f"tcp/{self.lab.address('router')}:7447"
        if args.secure:
            self.router = "tls/" + self.router.split("/", 1)[1]
        # Every sample and every lock-step answer crosses one process fewer when the simulator, which
        # talks to every host, is the router itself (lock-step missions ran about a tenth faster:
        # docs/deployment.md#the-simulator-as-router). The secure configs and the namespaced lab are
        # about the robot's own topology, so they keep a router process.
        self.own_router = not self.joined and bool(args.own_router or args.secure or self.lab is not None)
        self.secure_configs: dict[str, Path] = {}
        self.keys = Keys.resolve(args.ns)
        self.supervisor = Supervisor(console.log)
        self.monitor: MissionMonitor | None = None
        self.session = None
        self.up: set[str] = set()  # hosts whose liveliness token is there: set up and running
        self._up_lock = threading.Lock()
        self.interrupted = threading.Event()
        self.started_at = time.monotonic()
        self._cpu_from: tuple[float, dict[str, float]] | None = None  # (wall, each host's CPU s) at the first tick

    def mission_options(self) -> MissionOptions:
        a = self.args
        return MissionOptions(
            world_path=self.world_path, world=self.world, mode=a.mode, lockstep=a.rtf is None and a.clock == "sim",
            vehicle=a.vehicle, rtf=a.rtf or 1.0, clock=a.clock,
            host_args=dict(a.clock_shift), seed=a.seed, map_file=self.map_file.resolve(), ns=a.ns,
            log_level=a.log_level,
            connect={h: self.router for h in ROBOT_HOSTS},
            sim_listen=None if self.own_router or self.joined else self.router,
            wrap={h: self.lab.wrap(h) for h in ROBOT_HOSTS} if self.lab else {},
            zenoh_configs={h: self.secure_configs[identity_for(h)] for h in ROBOT_HOSTS} if self.secure_configs
            else {},
        )

    def _timing(self) -> str:
        if self.args.clock == "wall":
            return "real time, every host on its own system clock"
        return "lock-step" if self.args.rtf is None else f"rtf {self.args.rtf:g}"

    def router_spec(self) -> HostSpec:
        config = ["--zenoh-config", str(self.secure_configs["router"])] if self.secure_configs else []
        return HostSpec("router", python_module("deploy.router", "--listen", self.router, *config,
                                                *(["--ns", self.args.ns] if self.args.ns else [])),
                        env={"PYTHONUNBUFFERED": "1"}, wrap=self.lab.wrap("router") if self.lab else [])

    def recorder_spec(self) -> HostSpec:
        argv = python_module("bag.record", "-o", str(self.args.record.resolve()), "--connect", self.router,
                             "--clock", self.args.clock, *(["--ns", self.args.ns] if self.args.ns else []),
                             *[a for expr in self.args.record_exclude for a in ("--exclude", expr)])
        if self.secure_configs:
            argv += ["--zenoh-config", str(self.secure_configs["tools"])]
        # In --netns runs it shares the launcher's namespace, which children inherit.
        return HostSpec("recorder", argv, env={"PYTHONUNBUFFERED": "1"})

    def start(self) -> None:
        if not self.joined and self.lab is None and (problem := port_in_use.conflict(self.router)):
            raise PortInUse(problem)
        self.out.mkdir(parents=True, exist_ok=True)
        say = self.console.log
        if self.args.secure:
            host_ip = self.router.split("/", 1)[1].rsplit(":", 1)[0]
            self.secure_configs = make_all(self.out / "tls", self.keys.ns, router_ips=[host_ip],
                                           listen=self.router, connect=self.router)
            say(f"{'launcher':<9}| mTLS and access control: certificates and configs in {self.out / 'tls'}")
        say(f"{'launcher':<9}| world {self.world.name} ({self.world_path}), mode {self.args.mode}, "
            f"{self._timing()}, seed {self.args.seed}, "
            f"router {self.router}, run directory {self.out}")
        specs = host_specs(self.mission_options())
        tools = self.secure_configs.get("tools")
        launcher_session = SessionOptions(config_file=tools, connect=[self.router], connect_timeout_s=10.0)
        waited: list[str] = []  # started before the others, still to be seen started
        if self.joined:  # every host a client of the router that is there, the simulator too
            self.session = open_session(launcher_session, "client")  # unreachable: say so before starting any
            say(f"{'launcher':<9}| joined the Zenoh router at {self.router}")
        elif self.own_router:
            router = self.supervisor.start(self.router_spec())
            say(f"{'launcher':<9}| router started (pid {router.proc.pid})")
            self._wait_listening(router, self.router, 20.0)
        else:  # the simulator first: it is the router the others connect to
            sim = self._start(specs.pop(0))
            say(f"{'launcher':<9}| sim started (pid {sim.proc.pid}), the network's router")
            # The others start as soon as it listens, not once it has loaded its world: their imports and
            # set-up then overlap its own (a second of the start-up).
            self._wait_listening(sim, self.router, SIM_START_TIMEOUT_S)
            waited.append("sim")
        if self.session is None:
            self.session = open_session(launcher_session, "client")
        self._watch_tokens()
        rules = MissionRules(goal=self.world.goal, timeout_s=self.args.timeout, stuck_after_s=self.args.stuck_after)
        self.monitor = MissionMonitor(self.session, self.keys, self.world, rules, emit=say,
                                      vehicle=self.args.vehicle, odom_in_sim_time=self.args.clock == "sim")
        if self.args.record is not None:
            specs.insert(0, self.recorder_spec())
        if self.args.ros2:
            specs.append(ros2_bridge_spec(self.mission_options(), self.router, self.args.ros_domain_id))
        for spec in specs:
            child = self._start(spec)
            say(f"{'launcher':<9}| {spec.name} started (pid {child.proc.pid})")
        self._wait_started(waited + [spec.name for spec in specs])
        self.startup_s = time.monotonic() - self.started_at
        say(f"{'launcher':<9}| all hosts up after {self.startup_s:.1f} s")

    @staticmethod
    def _wait_listening(child: Child, endpoint: str, timeout_s: float) -> None:
        """Until ``child`` accepts TCP connections at ``endpoint``; its exit (a port in use) says why."""
        host, _, port = endpoint.split("/", 1)[1].rpartition(":")
        deadline = time.monotonic() + timeout_s
        while True:
            if child.proc.poll() is not None:
                raise ProcessStartError(f"{child.name}: exited with {child.proc.returncode} before it listened:\n"
                                        f"{child.text()[-2000:]}")
            try:
                socket.create_connection((host.strip("[]"), int(port)), timeout=0.2).close()
                return
            except OSError:
                if time.monotonic() > deadline:
                    raise ProcessStartError(f"{child.name} not listening on {endpoint} within {timeout_s:.0f} s") \
                        from None
                time.sleep(0.02)  # polling a port: nothing signals that it opened

    def _watch_tokens(self) -> None:
        """Keep :attr:`up`: the hosts whose liveliness token is declared (the tokens there already too)."""
        def on_token(sample: zenoh.Sample) -> None:
            host = self.keys.host_from_alive(str(sample.key_expr))
            with self._up_lock:
                (self.up.add if sample.kind == zenoh.SampleKind.PUT else self.up.discard)(host)

        assert self.session is not None
        self._token_watch = self.session.liveliness().declare_subscriber(self.keys.alive_all(), on_token,
                                                                         history=True)

    def _start(self, spec: HostSpec) -> Child:
        spec.restart = not self.args.no_restart
        return self.supervisor.start(spec)

    def _wait_started(self, names: list[str]) -> None:
        """Until every host of ``names`` has declared its liveliness token (it does once set up)."""
        # Polled rather than blocking on one child, so Ctrl-C and restarts are seen.
        deadline = time.monotonic() + START_TIMEOUT_S
        waiting = list(names)
        while waiting and not self.interrupted.is_set():
            with self._up_lock:
                waiting = [n for n in waiting if n not in self.up]
            if time.monotonic() > deadline:
                raise ProcessStartError(f"{', '.join(waiting)} not started within {START_TIMEOUT_S:.0f} s")
            self.interrupted.wait(0.1)

    def watch(self) -> str:
        """Wait for the outcome (or Ctrl-C); returns the outcome word."""
        assert self.monitor is not None
        last_sim, last_advance = -1.0, time.monotonic()
        while not self.interrupted.is_set():
            if self.monitor.finished.wait(0.25):
                break
            self.monitor.check_liveness()
            self.console.progress(self.monitor.progress_line())
            sim = self.monitor.state.sim_time_s
            if sim > 0.0 and self._cpu_from is None:  # the hosts' start-up is not the mission's CPU
                self._cpu_from = (time.monotonic(), self.supervisor.cpu_seconds())
            if sim > last_sim:
                last_sim, last_advance = sim, time.monotonic()
            elif time.monotonic() - last_advance > STALL_AFTER_S:
                self.console.say(f"{'launcher':<9}| sim time has not advanced for {STALL_AFTER_S:.0f} s; giving up")
                self.monitor.state.outcome = "timeout"
                break
        self.console.end_progress()
        if self.interrupted.is_set():
            return "interrupted"
        return self.monitor.state.outcome or "timeout"

    def stop(self) -> dict:
        self.peak_rss_mb = self.supervisor.peak_rss_mb()  # before they exit
        if self._cpu_from is not None:
            (t0, before), now = self._cpu_from, self.supervisor.cpu_seconds()
            wall = max(time.monotonic() - t0, 1e-9)
            self.cpu_cores = {h: round((now[h] - before[h]) / wall, 3) for h in now if h in before}
        t0 = time.monotonic()
        # The simulator stops with the hosts even when it is the router: left to the last, a lock-step
        # simulator whose members had all gone ran on unchecked, seconds of sim time into the recording.
        codes = self.supervisor.stop(grace_s=2.5, last=("recorder", "router") if self.own_router else ("recorder",))
        if self.monitor is not None:
            self.monitor.close()
        if self.session is not None:
            self.session.close()
        self.console.log(f"{'launcher':<9}| all hosts stopped in {time.monotonic() - t0:.1f} s")
        return codes

    def report(self, outcome: str) -> dict:
        assert self.monitor is not None
        summary = self.monitor.summary(self.world.name, self.args.mode, self.args.seed,
                                       time.monotonic() - self.started_at)
        summary["outcome"] = outcome
        summary["vehicle"] = self.args.vehicle.name
        summary["startup_s"] = round(getattr(self, "startup_s", math.nan), 2)  # launch to all hosts up
        if self.args.record is not None:
            summary["recording"] = str(self.args.record)
        peaks = getattr(self, "peak_rss_mb", {})
        summary["peak_rss_mb"] = {**peaks, "total": round(sum(peaks.values()), 1)}
        # cores the hosts used while the mission ran (CPU seconds over wall seconds, from the first tick)
        cores = getattr(self, "cpu_cores", {})
        summary["cpu_cores"] = {**cores, "total": round(sum(cores.values()), 3)}
        summary["restarts"] = {name: self.supervisor.restarts(name) for name in self.supervisor.names()
                               if self.supervisor.restarts(name)}
        self.summary_path.parent.mkdir(parents=True, exist_ok=True)
        self.summary_path.write_text(json.dumps(summary, indent=2) + "\n")
        mission_figure(self.figure_path, self.world, self.monitor.trajectory(), self.monitor.state.last_plan,
                       self.map_file if self.map_file.exists() else None, summary, vehicle=self.args.vehicle)
        return summary


def print_summary(console: Console, summary: dict, summary_path: Path, figure_path: Path) -> None:
    console.say("")
    console.say(f"outcome: {summary['outcome']}")
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        if key != "outcome":
            console.say(f"  {key:<{width}}  {value}")
    console.say(f"summary: {summary_path}")
    console.say(f"figure:  {figure_path}")


def run_in_netns(parser: argparse.ArgumentParser, argv: list[str]) -> int:
    """Make the namespaces, run the launcher inside its own one, remove them."""
    reason = unavailable_reason()
    if reason:
        parser.exit(EXIT_USAGE, f"lagr up: error: --netns: {reason}\n")
    lab = NetnsLab(LAB_MEMBERS)
    inner = [a for a in argv if a != "--netns"]
    try:
        lab.create()
    except NetnsError as exc:
        parser.exit(EXIT_START_FAILED, f"lagr up: error: --netns: {exc}\n")
    print(f"launcher | network namespaces {lab.prefix}-*: " +
          ", ".join(f"{m} {lab.address(m)}" for m in lab.members), flush=True)
    try:
        child = subprocess.Popen([*lab.wrap("launcher"), sys.executable, "-m", "deploy.up", *inner,
                                  "--lab-prefix", lab.prefix], env={**os.environ, "PYTHONUNBUFFERED": "1"})

        def forward(sig, _frame) -> None:
            child.send_signal(sig)

        previous = {sig: signal.signal(sig, forward) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            return child.wait()
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
    finally:
        lab.remove()


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    if args.connect is not None and (args.router or args.own_router or args.secure or args.netns):
        parser.exit(EXIT_USAGE, "lagr up: error: --connect joins a router that is there; it goes with none of "
                                "--router, --own-router, --secure, --netns\n")
    if args.clock == "wall" and args.rtf not in (None, 1.0):
        parser.exit(EXIT_USAGE, "lagr up: error: --clock wall runs at real time: no --rtf but 1\n")
    if args.clock_shift and args.clock != "wall":
        parser.exit(EXIT_USAGE, "lagr up: error: --clock-shift shifts a system clock: it needs --clock wall\n")
    if args.ros2 and args.secure:
        parser.exit(EXIT_USAGE, "lagr up: error: --ros2 with --secure: the access-control list does not grant "
                                "ROS 2's keys (see docs/ros2.md)\n")
    if args.netns and not args.lab_prefix:
        return run_in_netns(parser, argv)
    console = Console(quiet=args.quiet)
    try:
        launch = Launch(args, console)
    except (WorldError, OSError) as exc:
        parser.exit(EXIT_USAGE, f"lagr up: error: {exc}\n")

    outcome = "interrupted"
    with stop_on_signals(launch.interrupted.set):  # set from a thread of its own: lagr.hosting.signals
        try:
            launch.start()
        except PortInUse as exc:
            console.say(f"lagr up: {exc}")
            return EXIT_START_FAILED
        except (ProcessStartError, RouterUnreachable) as exc:
            console.say(f"lagr up: a host failed to start: {exc}")
            launch.stop()
            return EXIT_START_FAILED
        if not launch.interrupted.is_set():
            outcome = launch.watch()
        console.say(f"{'launcher':<9}| run ended: {outcome}; stopping the robot")
        launch.stop()
        summary = launch.report(outcome)
        print_summary(console, summary, launch.summary_path, launch.figure_path)
        return EXIT_CODES.get(outcome, EXIT_INTERRUPTED)


if __name__ == "__main__":
    sys.exit(main())
