"""``lagr record``: every message on ``<ns>/**`` (or the given keys) to MCAP.

A host like the others (status on ``<ns>/recorder/status``, liveliness, Ctrl-C),
so a supervisor sees it. Zenoh callbacks only queue the sample; one writer
thread encodes nothing (the payloads already are CDR) and appends to the
file, closing the chunk in progress at least once a second so a killed
recorder loses at most the last second. Ctrl-C (SIGINT/SIGTERM) writes the
summary and index. ``log_time`` is the host clock: wall time, or sim time
with ``--clock sim`` -- where a clock sample itself is logged at the time it
carries: the recorder's clock follows the clock on another subscription, whose
callbacks may run ahead of this one's, and under load the clock channel was
logged up to 0.2 s late, in bursts.
"""

from __future__ import annotations

import argparse
import queue
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import zenoh

from bag.keyfilter import KeyFilter
from bag.mcap_io import McapSink
from lagr.hosting.argtypes import positive
from lagr.hosting.host import Host, HostError
from lagr.wire import messages

FLUSH_PERIOD_S = 1.0
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"


class Recorder(Host):
    """Writes every sample it hears to an MCAP file."""

    name = "recorder"
    prog = "lagr record"

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.mcap", help="output file")
        parser.add_argument("--keys", action="append", metavar="EXPR",
                            help="Zenoh key expression to record (repeatable; default <ns>/**)")
        parser.add_argument("--exclude", action="append", default=[], metavar="EXPR",
                            help="leave out keys matching EXPR, e.g. the camera streams NS/sim/camera/** (repeatable)")
        parser.add_argument("--compression", choices=("zstd", "lz4", "none"), default="zstd",
                            help="chunk compression (default zstd)")
        parser.add_argument("--flush-period", type=positive, default=FLUSH_PERIOD_S, metavar="S",
                            help="close a chunk and write it out at least this often (default 1 s)")

    def __init__(self, args: argparse.Namespace) -> None:
        super().__init__(args)
        if args.output.suffix != ".mcap":
            raise HostError(f"{args.output}: the output file must end in .mcap")
        if not args.output.parent.exists():
            raise HostError(f"{args.output.parent}: no such directory")
        self.queue: queue.SimpleQueue = queue.SimpleQueue()
        self.per_key: Counter[str] = Counter()
        self.received = 0
        self.written = 0
        self.untyped = 0
        self.sink: McapSink | None = None
        self.subscribers: list = []
        self.filter = KeyFilter((), args.exclude)

    def setup(self) -> None:
        self.sink = McapSink(self.args.output, compression=self.args.compression)
        for expr in self.args.keys or [self.keys.everything()]:
            self.subscribers.append(self.session.declare_subscriber(expr, self._on_sample))
        self.log.info("recording %s to %s", ", ".join(self.args.keys or [self.keys.everything()]), self.args.output)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        # Keep the callback short: stamp, copy, queue. The writer thread does the rest.
        key = str(sample.key_expr)
        if self.filter.exclude and not self.filter(key):
            return
        payload = sample.payload.to_bytes()
        self.queue.put((key, str(sample.encoding), payload, self._log_time_ns(key, payload)))
        self.received += 1

    def _log_time_ns(self, key: str, payload: bytes) -> int:
        now = self.now_ns()
        if self.args.clock == "sim" and key == self.keys.clock():
            try:
                carried = int(round(messages.seconds(messages.decode(payload, CLOCK_TYPE).clock) * 1e9))
            except messages.DecodeError:
                return now  # garbage on the clock key is logged like anything else
            if 0 <= carried and abs(carried - now) < 10 * 10**9:  # and an absurd clock is not believed
                return carried
        return now

    def now_ns(self) -> int:
        return int(round(self.clock.now() * 1e9)) if self.args.clock == "sim" else time.time_ns()

    def run(self) -> None:
        last_flush = time.monotonic()
        while not self.stop_event.is_set():
            self._drain(timeout=0.1)
            if time.monotonic() - last_flush >= self.args.flush_period:
                self.sink.flush()
                last_flush = time.monotonic()
        self._drain(timeout=0.0)

    def _drain(self, timeout: float) -> None:
        try:
            item = self.queue.get(timeout=timeout) if timeout else self.queue.get_nowait()
        except queue.Empty:
            return
        while True:
            self._write(*item)
            try:
                item = self.queue.get_nowait()
            except queue.Empty:
                return

    def _write(self, key: str, encoding: str, payload: bytes, stamp_ns: int) -> None:
        typename = messages.type_from_encoding(encoding)
        if typename is None:
            self.untyped += 1
            self._log_rarely("untyped", "not recorded: %s has no ROS 2 type in its encoding (%r)", key, encoding)
            self.count("untyped")
            return
        try:
            self.sink.write(key, typename, payload, stamp_ns)
        except messages.DecodeError as exc:
            self.count("unknown_type")
            self._log_rarely("unknown_type", "not recorded: %s: %s", key, exc)
            return
        self.written += 1
        self.per_key[key] += 1

    def teardown(self) -> None:
        for subscriber in self.subscribers:  # nothing more arrives; what did is written
            subscriber.undeclare()
        self.subscribers.clear()
        if self.sink is not None:
            self._drain(timeout=0.0)
            self.sink.close()
            self.log.info("wrote %d messages on %d keys to %s", self.written, len(self.per_key), self.args.output)

    def status_values(self) -> dict[str, object]:
        return {"received": self.received, "written": self.written, "backlog": self.queue.qsize(),
                "keys": len(self.per_key)}


def main(argv: Sequence[str] | None = None) -> int:
    return Recorder.main(argv)


if __name__ == "__main__":
    raise SystemExit(main())
