"""The lifecycle every host shares: arguments, session, clock, status, stop.

A host subclasses :class:`Host`, sets ``name`` (its key path, such as
``planner`` or ``eye/left``), and overrides :meth:`setup` (declare
subscriptions and publishers; nothing of the kind happens in ``__init__``),
:meth:`loops` (its periodic work as :class:`lagr.timing.clock.RateLoop` s, which the
default :meth:`run` runs on the host's clock, lock-step or not) and
:meth:`teardown`. ``Host.main`` parses the command line, opens the Zenoh
session, announces a liveliness token ``<ns>/alive/<name>``, publishes its
counters on ``<ns>/<name>/status`` at 1 Hz as a DiagnosticArray, and stops
cleanly within 2 s on SIGINT or SIGTERM.

Subscriptions made with :meth:`Host.subscribe` decode with the shared codec;
a malformed sample is counted and dropped, so is one that decodes but is
implausible (:mod:`lagr.wire.validate`: non-finite numbers, oversized arrays,
absurd stamps; counted as ``rejected``), and an exception in a handler is
logged and counted, never fatal. In lock-step (``--lockstep``) the host's
session is lossless: every publisher on it, the Zenoh CAN bus's too, waits when
a queue on the way is full instead of dropping the sample
(``SessionOptions.lossless``). ``--rt-priority N`` runs the host's threads,
Zenoh's among them, at real-time priority N (:mod:`lagr.hosting.realtime`);
``--cpu-latency-us N`` keeps the machine's idle cores within N µs of waking
while the host runs (:mod:`lagr.hosting.cpu_latency`).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable, Sequence
from typing import Any

import zenoh

from lagr.hosting import cpu_latency, realtime
from lagr.hosting.argtypes import bounded, positive
from lagr.hosting.session import (
    RouterUnreachable,
    SessionConfigError,
    SessionOptions,
    add_session_arguments,
    in_arrival_order,
    open_session,
)
from lagr.hosting.signals import stop_on_signals
from lagr.timing import time_sync
from lagr.timing.clock import Clock, ClockShift, RateLoop, SimClock, WallClock
from lagr.wire import messages, status, validate
from lagr.wire.keys import KeyExprError, Keys

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_UNREACHABLE = 3
EXIT_FAILED = 4

STATUS_PERIOD_S = 1.0
GIL_SWITCH_S = 0.0005




class HostError(RuntimeError):
    """A host cannot start; the message is shown to the user as it is."""


class TypedPublisher:
    """A Zenoh publisher that encodes one message type and counts what it sends."""

    def __init__(self, host: Host, key: str, typename: str) -> None:
        self.key = key
        self.typename = typename
        self._host = host
        messages.prepare(typename)
        self._publisher = host.session.declare_publisher(
            key, encoding=zenoh.Encoding(messages.encoding_for(typename))
        )

    def put(self, msg: Any) -> None:
        self.put_encoded(messages.encode(msg))

    def put_encoded(self, data: bytes) -> None:
        """Publish a message already encoded as this publisher's type (e.g. on another thread)."""
        self._publisher.put(data)
        self._host.count("out")

    def undeclare(self) -> None:
        self._publisher.undeclare()


class Host:
    """Base of every host process. See the module docstring."""

    name = "host"
    description = ""
    default_mode = "client"
    clock_source = False  # the simulator publishes the clock rather than following it
    time_reference = False  # the low-level host: its clock stamps the pose, the others measure theirs against it
    prog: str | None = None  # the command's name in messages (default: python -m PACKAGE)

    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.keys = Keys.resolve(args.ns)
        self.name = self.host_name(args)
        self.log = logging.getLogger(self.name)
        self.stop_event = threading.Event()
        self.counters: Counter[str] = Counter()
        self._counter_lock = threading.Lock()
        self.session: zenoh.Session | None = None
        self.clock: Clock = WallClock(_clock_shift(args))
        self.clock_agreement = time_sync.ClockAgreement(None, role="sim clock")
        self._declared: list[Any] = []
        self._loops: list[RateLoop] = []
        self._status_thread: threading.Thread | None = None
        self._status_publisher: TypedPublisher | None = None
        self._token = None
        self.started_at = time.monotonic()
        self.scheduling = "other"
        self.cpu_latency: cpu_latency.CpuLatencyRequest | None = None

    # --- what subclasses override ------------------------------------------

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        """Add this host's own options."""

    @classmethod
    def host_name(cls, args: argparse.Namespace) -> str:
        return cls.name

    def setup(self) -> None:
        """Declare subscriptions and publishers; called once the session is open."""

    def loops(self) -> list[RateLoop]:
        """The host's periodic work, asked once after ``setup``; ``run`` runs it on the host's clock.

        In lock-step the simulator waits at its first tick until every one of them has
        started, so they begin at the same sim time in every run.
        """
        return []

    def run(self) -> None:
        """The main loop: the host's rate loops, each on a thread of its own but the first; must
        return soon after ``stop_event`` is set."""
        if not self._loops:
            self.stop_event.wait()
            return
        others = [threading.Thread(target=self.clock.run, args=(loop, self.stop_event), daemon=True,
                                   name=f"{self.name}-loop-{i}") for i, loop in enumerate(self._loops[1:], 1)]
        for thread in others:
            thread.start()
        try:
            self.clock.run(self._loops[0], self.stop_event)
        finally:
            for thread in others:
                thread.join(timeout=2.0)

    def teardown(self) -> None:
        """Release what setup made (declared entities are released anyway)."""

    def on_clock_jump(self, old: float, new: float) -> None:
        """The clock went back from ``old`` to ``new``: reset time-based state."""
        self.log.warning("clock jumped back from %.3f to %.3f s; resetting time-based state", old, new)

    # the status fields of a host from outside this project (a shipped host's are declared in lagr/wire/status.py)
    status_fields: tuple[status.Field, ...] = ()

    def status_values(self) -> dict[str, Any]:
        """This kind of host's own status fields, typed (each declared in ``lagr/wire/status.py`` or
        :attr:`status_fields`; a value of None is left out)."""
        return {}

    def status_counters(self) -> dict[str, int]:
        """Counts this kind of host keeps outside :meth:`count` (per CAN error kind, per frame, ...), for the
        status's counters."""
        return {}

    # --- helpers for subclasses --------------------------------------------

    def count(self, what: str, n: int = 1) -> None:
        with self._counter_lock:
            self.counters[what] += n

    def publisher(self, key: str, typename: str) -> TypedPublisher:
        pub = TypedPublisher(self, key, typename)
        self._declared.append(pub)
        return pub

    def subscribe(self, key: str, typename: str, handler: Callable[[Any], None]) -> Any:
        """Call ``handler(msg)`` for every valid ``typename`` sample on ``key``."""
        messages.prepare(typename)  # not on the first sample's time

        def on_sample(sample: zenoh.Sample) -> None:
            self.count("in")
            try:
                msg = messages.decode_sample(sample.payload.to_bytes(), str(sample.encoding), typename)
            except messages.DecodeError as exc:
                self.count("malformed")
                self._log_rarely("malformed", "dropped malformed sample on %s: %s", str(sample.key_expr), exc)
                return
            reason = validate.problem(msg, self.clock.now() if getattr(self.clock, "started", True) else 0.0)
            if reason is not None:
                self.count("rejected")
                self._log_rarely("rejected", "dropped implausible sample on %s: %s", str(sample.key_expr), reason)
                return
            try:
                handler(msg)
            except Exception:  # a handler bug must not take the host down
                self.count("handler_errors")
                self.log.exception("handler for %s failed; sample dropped", key)
                self.count("dropped")

        subscriber = self.session.declare_subscriber(key, in_arrival_order(on_sample))
        self._declared.append(subscriber)
        return subscriber

    def _log_rarely(self, kind: str, fmt: str, *args: Any) -> None:
        # The first few of each kind are worth reading; a flood is not.
        n = self.counters[kind]
        if n <= 3 or n in (10, 100, 1000) or n % 10000 == 0:
            self.log.warning(fmt + " (%d so far)", *args, n)

    # --- machinery ---------------------------------------------------------

    def session_options(self) -> SessionOptions:
        """The Zenoh session this host opens: its command line's, and what the host itself asks for."""
        options = SessionOptions.from_args(self.args)
        # In lock-step nothing may be lost, and the simulator waits for a slow host anyway.
        options.lossless = bool(getattr(self.args, "lockstep_participant", False))
        return options

    def start(self) -> None:
        # Before the session opens: the threads Zenoh starts then inherit the priority.
        realtime.set_priority(getattr(self.args, "rt_priority", 0))
        self.scheduling = realtime.describe()
        if (latency_us := getattr(self.args, "cpu_latency_us", None)) is not None:
            self.cpu_latency = cpu_latency.request(latency_us)
        self.session = open_session(self.session_options(), self.default_mode)
        if self.args.clock == "sim":
            clock = SimClock()
            clock.attach(self.session, self.keys.clock())
            self.clock = clock
        self.clock.on_jump(self.on_clock_jump)
        self._start_time_sync()
        self._status_publisher = self.publisher(self.keys.status(self.name), status.ARRAY)
        self.setup()
        self._loops = self.loops()
        # Join only once set up: a member holds the simulator at its first tick until its rate
        # loops start, and a slow setup (a first run compiling its caches) would
        # hold everyone that long, and past --drop-after be dropped.
        if getattr(self.args, "lockstep_participant", False) and not self.clock_source:
            self._join_lockstep()
        self._status_thread = threading.Thread(target=self._status_loop, name=f"{self.name}-status", daemon=True)
        self._status_thread.start()
        # Declared once set up: the token says the host is up (what lagr up waits for), and goes when it stops.
        self._token = self.session.liveliness().declare_token(self.keys.alive(self.name))
        self.log.info("started (ns=%s, clock=%s)", self.keys.ns, self.args.clock)

    def _start_time_sync(self) -> None:
        """The reference answers time exchanges; a host on the system clock measures its offset against it."""
        if self.time_reference:
            self._declared.append(time_sync.serve_reference(self.session, self.keys.time_reference(), self.clock.now))
            self.clock_agreement = time_sync.ClockAgreement(None, role="reference")
        elif (clock := self.time_sync_clock()) is not None:
            monitor = time_sync.OffsetMonitor(self.session, self.keys.time_reference(), clock.now)
            self.clock_agreement = time_sync.ClockAgreement(monitor, self.args.clock_offset_warn_ms,
                                                            self.args.clock_offset_max_ms, self.log)
            monitor.start()

    def time_sync_clock(self) -> Clock | None:
        """The clock to measure against the reference's: the host's own when it is the system's."""
        return self.clock if self.args.clock == "wall" else None

    def _join_lockstep(self) -> None:
        if not isinstance(self.clock, SimClock):
            raise HostError("--lockstep needs --clock sim")
        done = self.publisher(self.keys.lockstep_done(self.name), "lagr_msgs/msg/LockstepTick")
        tick_type = "lagr_msgs/msg/LockstepTick"

        def ack(tick_ns: int, next_ns: int) -> None:
            done.put(messages.default(tick_type, host=self.name, tick=tick_ns, next=next_ns))

        self.clock.enable_lockstep(ack, loops=len(self._loops))
        self._declared.append(self.session.liveliness().declare_token(self.keys.lockstep_member(self.name)))

    def status_message(self) -> Any:
        with self._counter_lock:
            counters = dict(self.counters)
        for name in ("in", "out", "dropped", "malformed"):
            counters.setdefault(name, 0)
        if isinstance(self.clock, SimClock):
            counters["clock_malformed"] = self.clock.malformed
            counters["clock_ticks_missed"] = self.clock.ticks_missed
        counters.update(self.status_counters())
        values: dict[str, Any] = {
            "uptime_s": time.monotonic() - self.started_at, "pid": os.getpid(), "clock_epoch": self.clock.epoch,
            "time_s": self.clock.now(), "scheduling": self.scheduling,
            "cpu_latency_us": self.cpu_latency.latency_us if self.cpu_latency is not None else None,
            **self.clock_agreement.status_values(), **self.status_values(),
        }
        kv = messages.msg_class("diagnostic_msgs/msg/KeyValue")

        def entry(name: str, pairs: list[tuple[str, str]]) -> Any:
            return messages.default("diagnostic_msgs/msg/DiagnosticStatus", level=0, name=name,
                                    message="running", hardware_id=self.name,
                                    values=[kv(key=k, value=v) for k, v in pairs])

        return messages.default(status.ARRAY, header=messages.header(self.clock.now()), status=[
            entry(self.name, status.encode_fields(self.name, values, self.status_fields)),
            entry(self.name + status.COUNTERS_SUFFIX, status.encode_counters(dict(sorted(counters.items())))),
        ])

    def _status_loop(self) -> None:
        # Status runs on wall time so a paused simulation still shows liveness.
        while not self.stop_event.wait(STATUS_PERIOD_S):
            self.clock_agreement.check()
            try:
                self._status_publisher.put(self.status_message())
            except Exception:
                self.log.exception("status publish failed")

    def request_stop(self, *_: Any) -> None:
        self.stop_event.set()

    def close(self) -> None:
        self.stop_event.set()
        if self._status_thread is not None:
            self._status_thread.join(timeout=1.0)
        try:
            self.teardown()
        except Exception:
            self.log.exception("teardown failed")
        self.clock_agreement.close()
        self.clock.close()  # first: no lock-step answer is then on its way out as its publisher goes
        for entity in reversed(self._declared):
            try:
                entity.undeclare()
            except Exception:
                pass
        self._declared.clear()
        if self._token is not None:
            self._token.undeclare()
            self._token = None
        if self.session is not None:
            self.session.close()
            self.session = None
        if self.cpu_latency is not None:  # last: the host's own stopping is still real-time work
            self.cpu_latency.release()
        self.log.info("stopped")

    # --- entry point -------------------------------------------------------

    @classmethod
    def build_parser(cls) -> argparse.ArgumentParser:
        parser = argparse.ArgumentParser(
            prog=cls.prog or f"python -m {cls.__module__.split('.')[0]}",
            description=cls.description or cls.__doc__,
        )
        add_common_arguments(parser, cls.default_mode)
        cls.add_arguments(parser)
        return parser

    @classmethod
    def main(cls, argv: Sequence[str] | None = None) -> int:
        parser = cls.build_parser()
        args = parser.parse_args(argv)
        configure_logging(args.log_level)
        try:
            host = cls(args)
        except (KeyExprError, HostError, ValueError) as exc:
            parser.exit(EXIT_USAGE, f"{parser.prog}: error: {exc}\n")
        return run_host(host)


def add_common_arguments(parser: argparse.ArgumentParser, default_mode: str = "client") -> None:
    parser.add_argument("--ns", default=None, help="key namespace (default: $LAGR_NS or 'lagr')")
    parser.add_argument(
        "--clock",
        choices=("wall", "sim"),
        default=os.environ.get("LAGR_CLOCK", "wall"),
        help="time source: wall time, or the simulator's <ns>/clock (default: $LAGR_CLOCK or wall)",
    )
    parser.add_argument("--log-level", default=os.environ.get("LAGR_LOG", "INFO"), help="logging level (default INFO)")
    parser.add_argument(
        "--lockstep",
        dest="lockstep_participant",
        action="store_true",
        help="take part in the simulator's lock-step (needs --clock sim): sim time waits for this host",
    )
    parser.add_argument(
        "--rt-priority",
        type=_option_type(realtime.parse_priority),
        default=0,
        metavar="N",
        help="run every thread at real-time (SCHED_FIFO) priority N, 1-99; needs root or CAP_SYS_NICE "
        "(default 0: off)",
    )
    parser.add_argument(
        "--cpu-latency-us",
        type=_option_type(cpu_latency.parse_latency_us),
        default=None,
        metavar="N",
        help="while the host runs, keep every core of the machine within N microseconds of waking "
        "(Linux CPU latency QoS, /dev/cpu_dma_latency; 0: idle cores poll instead of sleeping, at a cost "
        "in power); needs root or a udev rule (default: no request)",
    )
    clocks = parser.add_argument_group("time across computers (the system clock against the low-level host's)")
    clocks.add_argument("--clock-offset-warn-ms", type=positive, default=time_sync.WARN_MS, metavar="MS",
                      help=f"warn when this computer's clock is further off (default {time_sync.WARN_MS:g})")
    clocks.add_argument("--clock-offset-max-ms", type=positive, default=time_sync.MAX_MS, metavar="MS",
                      help=f"an eye stops mapping while its clock is further off (default {time_sync.MAX_MS:g})")
    clocks.add_argument("--clock-shift-ms", type=bounded(-1e6, 1e6), default=0.0, metavar="MS",
                      help="for tests and debugging: read the system clock MS ahead (behind if negative)")
    clocks.add_argument("--clock-shift-for", type=positive, default=None, metavar="S",
                      help="... for the first S seconds after start only (default: as long as the host runs)")
    add_session_arguments(parser, default_mode)


def _clock_shift(args: argparse.Namespace) -> ClockShift | None:
    shift_ms = getattr(args, "clock_shift_ms", 0.0)
    if not shift_ms:
        return None
    ends = getattr(args, "clock_shift_for", None)
    return ClockShift(shift_ms / 1e3, None if ends is None else time.monotonic() + ends)


def _option_type(parse: Callable[[str], int]) -> Callable[[str], int]:
    """``parse`` as an argparse type: its ValueError's own message is the usage error (argparse's would
    only say "invalid value")."""

    def convert(text: str) -> int:
        try:
            return parse(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return convert


def configure_logging(level: str) -> None:
    logging.basicConfig(
        level=getattr(logging, str(level).upper(), logging.INFO),
        format="%(asctime)s %(levelname)-7s [%(name)s] %(message)s",
        stream=sys.stderr,
    )


def run_host(host: Host) -> int:
    """Start, run and stop ``host`` with signal handling; return the exit code."""
    # A host's threads hand the interpreter to each other at most every 0.5 ms (Python's
    # default is 5 ms): a clock sample or lock-step answer waiting behind a busy thread is
    # latency on every host's tick (in lock-step: rtf 1.6 -> 1.9 on 2 cores).
    sys.setswitchinterval(GIL_SWITCH_S)
    with stop_on_signals(host.request_stop):  # SIGINT, SIGTERM: stop from a thread of its own
        try:
            try:
                host.start()
            except (RouterUnreachable, SessionConfigError, HostError, realtime.RealtimeError,
                    cpu_latency.CpuLatencyError) as exc:
                print(f"{host.name}: {exc}", file=sys.stderr)
                return EXIT_UNREACHABLE if isinstance(exc, RouterUnreachable) else EXIT_USAGE
            try:
                host.run()
            except Exception:
                host.log.exception("host failed")
                return EXIT_FAILED
            return EXIT_OK
        finally:
            host.close()
