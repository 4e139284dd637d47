"""How far a host's clock is from the time reference's: NTP-style exchanges over Zenoh, a robust estimate.

On a robot of several computers each reads its own system clock, and the eyes look poses up, at their
images' stamps, in odometry the low-level host stamped. The low-level host is therefore the reference: it
answers a queryable (``Keys.time_reference``) with its clock at the request's arrival and at the answer's
departure. Every other host asks once a second and, with its own clock when it sent and when the answer
came, has four timestamps: the offset ``((t1 - t0) + (t2 - t3)) / 2`` and the round trip
``(t3 - t0) - (t2 - t1)``. The estimate is the median offset of the quarter of the last exchanges with the
shortest round trips (a delayed answer is asymmetric, and says least about the offset); its uncertainty
half the shortest round trip plus the range of those offsets. That is a bound, not a guess: an exchange's
offset is off the truth by at most half its round trip (however the delay splits between the two ways), and
the median is within the range of the exchange with the shortest one.

The bounds are judged with the uncertainty (:meth:`ClockAgreement.state`): an offset is over a bound only
when it is over by more than its uncertainty, within it only when it is within by as much, and *settling*
in between, until the estimate has settled (its uncertainty a quarter of the warning bound, or
``SETTLE_EXCHANGES`` exchanges made), when the estimate itself is judged. On a busy computer the first
exchanges can take tens of milliseconds, and a correct clock would otherwise be reported wrong; a clock
really over a bound is still found at the first exchange that is over it by more than its round trip.

Zenoh's own timestamps (its HLC) are not used: they are the router's hybrid logical clock, made to order
events, not to compare two hosts' system clocks.
"""

from __future__ import annotations

import logging
import statistics
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import zenoh

from lagr.wire import messages

EXCHANGE = "lagr_msgs/msg/TimeExchange"
PERIOD_S = 1.0
ANSWER_TIMEOUT_S = 0.5
WINDOW = 16  # exchanges the estimate is made from (16 s at one a second)
STEP_EXCHANGES, STEP_AGREE_S, STEP_S = 3, 0.002, 0.005  # 3 exchanges within 2 ms, 5 ms from the rest: a step
WARN_MS = 10.0  # default bound above which a host warns
MAX_MS = 50.0  # default bound above which an eye stops mapping
SETTLE_EXCHANGES = 8  # after this many exchanges an estimate is judged by itself, however wide
SETTLED_SHARE = 0.25  # or once its uncertainty is this share of the warning bound (2.5 ms of 10 ms)

log = logging.getLogger("time_sync")


def _ns(t: float) -> int:
    return int(round(t * 1e9))


def serve_reference(session: zenoh.Session, key: str, now: Callable[[], float]) -> zenoh.Queryable:
    """Answer time exchanges on ``key`` with the clock ``now``: the reference's side."""
    messages.prepare(EXCHANGE)

    def answer(query: zenoh.Query) -> None:
        received = now()
        try:
            asked = messages.decode(query.payload.to_bytes() if query.payload else b"", EXCHANGE)
        except messages.DecodeError:
            return  # not an exchange: no answer, the asker times out
        reply = messages.default(EXCHANGE, client_sent=asked.client_sent, server_received=_ns(received))
        reply.server_sent = _ns(now())
        query.reply(key, messages.encode(reply), encoding=zenoh.Encoding(messages.encoding_for(EXCHANGE)))

    return session.declare_queryable(key, answer)


@dataclass(frozen=True)
class Offset:
    """This host's clock minus the reference's, in seconds, and how sure the estimate is."""

    offset_s: float
    uncertainty_s: float
    exchanges: int


class OffsetEstimator:
    """The robust estimate over the last ``WINDOW`` exchanges."""

    def __init__(self, window: int = WINDOW) -> None:
        self.samples: deque[tuple[float, float]] = deque(maxlen=window)  # (offset, round trip)

    def add(self, t0: float, t1: float, t2: float, t3: float) -> None:
        """One exchange: sent t0 and received t3 on this clock, t1 and t2 on the reference's."""
        round_trip = (t3 - t0) - (t2 - t1)
        if round_trip < 0:  # impossible unless a clock jumped in the middle: it says nothing
            return
        # this host's clock minus the reference's (NTP's offset has the other sign)
        self.samples.append((((t0 - t1) + (t3 - t2)) / 2, round_trip))
        self._forget_before_a_step()

    def _forget_before_a_step(self) -> None:
        """A clock that stepped (chrony's ``makestep``, an operator's ``date -s``) gives exchanges that agree
        with each other and not with the window: keep only those, so the estimate follows in seconds, not
        after the window has turned over."""
        if len(self.samples) <= STEP_EXCHANGES:
            return
        recent = [offset for offset, _ in list(self.samples)[-STEP_EXCHANGES:]]
        older = [offset for offset, _ in list(self.samples)[:-STEP_EXCHANGES]]
        if max(recent) - min(recent) <= STEP_AGREE_S and \
                abs(statistics.median(recent) - statistics.median(older)) > STEP_S:
            for _ in older:
                self.samples.popleft()

    def estimate(self) -> Offset | None:
        if not self.samples:
            return None
        best = sorted(self.samples, key=lambda s: s[1])[:max(1, len(self.samples) // 4)]
        offsets = [offset for offset, _ in best]
        return Offset(statistics.median(offsets), best[0][1] / 2 + max(offsets) - min(offsets), len(self.samples))


class OffsetMonitor:
    """Asks the reference once a second (on a thread of its own) and keeps the estimate."""

    def __init__(self, session: zenoh.Session, key: str, now: Callable[[], float],
                 period_s: float = PERIOD_S) -> None:
        self.session, self.key, self.now, self.period_s = session, key, now, period_s
        self.estimator = OffsetEstimator()
        self.unanswered = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="time-sync", daemon=True)
        messages.prepare(EXCHANGE)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2 * ANSWER_TIMEOUT_S + 1)

    def offset(self) -> Offset | None:
        with self._lock:
            return self.estimator.estimate()

    def exchange(self) -> bool:
        """One exchange; whether the reference answered."""
        sent = self.now()
        payload = messages.encode(messages.default(EXCHANGE, client_sent=_ns(sent)))
        try:
            replies = self.session.get(self.key, payload=payload, timeout=ANSWER_TIMEOUT_S)
            for reply in replies:
                arrived = self.now()
                if reply.ok is None:
                    continue
                answer = messages.decode(reply.ok.payload.to_bytes(), EXCHANGE)
                if answer.client_sent != _ns(sent):
                    continue  # an answer to another exchange
                with self._lock:
                    self.estimator.add(sent, answer.server_received / 1e9, answer.server_sent / 1e9, arrived)
                return True
        except (zenoh.ZError, messages.DecodeError) as exc:
            log.debug("time exchange failed: %s", exc)
        self.unanswered += 1
        return False

    def _run(self) -> None:
        next_at = time.monotonic()
        while not self._stop.is_set():
            self.exchange()
            next_at += self.period_s
            if self._stop.wait(max(0.0, next_at - time.monotonic())):
                return


OK, WARN, OVER, UNKNOWN, SETTLING = "ok", "warn", "over", "unknown", "settling"
STATES = (OK, WARN, OVER, UNKNOWN, SETTLING)
_RANK = {OK: 0, UNKNOWN: 0, SETTLING: 0, WARN: 1, OVER: 2}


class ClockAgreement:
    """A host's view of its clock against the reference: the estimate, its state against the two bounds
    (judged with the estimate's uncertainty), a warning logged once each time the state gets worse (and a
    line when it is good again), status values."""

    def __init__(self, monitor: OffsetMonitor | None, warn_ms: float = WARN_MS, max_ms: float = MAX_MS,
                 logger: logging.Logger = log, role: str = "") -> None:
        self.monitor, self.warn_ms, self.max_ms, self.log = monitor, warn_ms, max_ms, logger
        self.role = role  # "reference" or "sim clock" when nothing is measured
        self._reported = OK

    def offset(self) -> Offset | None:
        return self.monitor.offset() if self.monitor is not None else None

    def settled(self, estimate: Offset) -> bool:
        """Whether ``estimate`` is judged by itself: narrow enough, or made of enough exchanges."""
        return estimate.exchanges >= SETTLE_EXCHANGES or \
            estimate.uncertainty_s * 1e3 <= SETTLED_SHARE * self.warn_ms

    def state(self) -> str:
        if self.monitor is None:
            return OK
        estimate = self.offset()
        if estimate is None:
            return UNKNOWN
        off_ms = abs(estimate.offset_s) * 1e3
        if self.settled(estimate):
            return OVER if off_ms > self.max_ms else WARN if off_ms > self.warn_ms else OK
        low, high = off_ms - estimate.uncertainty_s * 1e3, off_ms + estimate.uncertainty_s * 1e3
        return OVER if low > self.max_ms else WARN if low > self.warn_ms else OK if high <= self.warn_ms \
            else SETTLING

    def check(self) -> str:
        """The state, with a log line when it changed for the worse or came back to good (call at 1 Hz)."""
        state = self.state()
        if _RANK[state] > _RANK[self._reported]:
            estimate = self.offset()
            self.log.warning("this computer's clock is %+.1f ms (±%.1f) off the low-level host's, over the %s bound "
                             "of %g ms: synchronise the clocks (chrony; docs/deployment.md, Time on a robot with "
                             "several computers)", estimate.offset_s * 1e3, estimate.uncertainty_s * 1e3,
                             "hard" if state == OVER else "warning", self.max_ms if state == OVER else self.warn_ms)
        elif _RANK[state] < _RANK[self._reported] and state == OK:
            self.log.info("this computer's clock agrees with the low-level host's again")
        if state not in (UNKNOWN, SETTLING):
            self._reported = state
        return state

    def status_values(self) -> dict[str, object]:
        if self.monitor is None:
            return {"clock_offset": self.role or "n/a"}
        estimate = self.offset()
        values: dict[str, object] = {"clock_offset": self.state(), "clock_offset_unanswered": self.monitor.unanswered}
        if estimate is not None:
            values["clock_offset_ms"] = estimate.offset_s * 1e3
            values["clock_offset_uncertainty_ms"] = estimate.uncertainty_s * 1e3
            values["clock_offset_settled"] = self.settled(estimate)
        return values

    def close(self) -> None:
        if self.monitor is not None:
            self.monitor.stop()
