"""``lagr replay``: a recording published back onto Zenoh with its timing.

Messages go out in log-time order on their original keys and encodings,
spaced as they were recorded (divided by ``--rate``). The recorded clock
(``<ns>/clock``) goes out with them, so hosts on ``--clock sim`` follow the
recording as they would the simulator. ``--keys``/``--exclude`` choose keys
by Zenoh key expression (replay everything but the planner's own outputs and
run a fresh planner against it); ``--start S`` skips the first S seconds;
``--loop`` starts again at the end (hosts see the clock jump back and reset).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

import zenoh

from bag.keyfilter import KeyFilter
from bag.mcap_io import read_messages
from lagr.hosting.argtypes import non_negative, positive
from lagr.hosting.host import Host, HostError
from lagr.wire import messages

PROGRESS_PERIOD_S = 5.0


class Replay(Host):
    """Publishes a recording with its original timing."""

    name = "replay"
    prog = "lagr replay"

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("recording", type=Path, help="MCAP file written by lagr record")
        parser.add_argument("--rate", type=positive, default=1.0, help="speed-up factor (default 1: as recorded)")
        parser.add_argument("--keys", action="append", default=[], metavar="EXPR",
                            help="replay only keys matching EXPR (repeatable; default all)")
        parser.add_argument("--exclude", action="append", default=[], metavar="EXPR",
                            help="leave out keys matching EXPR, e.g. the planner's own outputs, "
                                 "NS/planner/** (repeatable)")
        parser.add_argument("--start", type=non_negative, default=0.0, metavar="S", help="skip the first S seconds")
        parser.add_argument("--loop", action="store_true", help="start again at the end until stopped")

    def __init__(self, args: argparse.Namespace) -> None:
        super().__init__(args)
        if not args.recording.is_file():
            raise HostError(f"{args.recording}: no such file")
        if args.start < 0:
            raise HostError("--start must not be negative")
        self.filter = KeyFilter(args.keys, args.exclude)
        self.publishers: dict[str, zenoh.Publisher] = {}
        self.sent = 0
        self.skipped = 0
        self.passes = 0  # times through the recording (--loop)

    def _publisher(self, key: str, typename: str) -> zenoh.Publisher:
        pub = self.publishers.get(key)
        if pub is None:
            pub = self.session.declare_publisher(key, encoding=zenoh.Encoding(messages.encoding_for(typename)))
            self.publishers[key] = pub
            self._declared.append(pub)
        return pub

    def _first_time(self) -> int | None:
        for m in read_messages(self.args.recording):
            return m.log_time_ns
        return None

    def run(self) -> None:
        first = self._first_time()
        if first is None:
            self.log.warning("%s holds no messages", self.args.recording)
            return
        start_ns = first + int(self.args.start * 1e9)
        while not self.stop_event.is_set():
            self._play_once(start_ns)
            self.passes += 1
            if not self.args.loop:
                break
        self.log.info("replayed %d messages (%d left out)", self.sent, self.skipped)

    def _play_once(self, start_ns: int) -> None:
        wall0 = time.monotonic()
        last_progress = wall0
        for m in read_messages(self.args.recording, start_ns=start_ns):
            if self.stop_event.is_set():
                return
            if not self.filter(m.key) or not m.typename:
                self.skipped += 1
                continue
            due = wall0 + (m.log_time_ns - start_ns) / 1e9 / self.args.rate
            delay = due - time.monotonic()
            if delay > 0 and self.stop_event.wait(delay):
                return
            self._publisher(m.key, m.typename).put(m.data)
            self.sent += 1
            self.count("out")
            now = time.monotonic()
            if now - last_progress >= PROGRESS_PERIOD_S:
                last_progress = now
                self.log.info("at %.1f s of the recording, %d messages sent", (m.log_time_ns - start_ns) / 1e9,
                              self.sent)

    def status_values(self) -> dict[str, object]:
        return {"sent": self.sent, "left_out": self.skipped, "loops": self.passes}


def main(argv: Sequence[str] | None = None) -> int:
    return Replay.main(argv)


if __name__ == "__main__":
    raise SystemExit(main())
