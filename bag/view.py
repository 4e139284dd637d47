"""``lagr view``: live Zenoh traffic in the Foxglove app.

Every sample on ``<ns>/**`` is forwarded, as the CDR it already is, to a
Foxglove SDK WebSocket server (``ws://127.0.0.1:8765`` by default) on topic
``/<key>`` with its ``ros2msg`` schema; the derived viewer topics
(:mod:`bag.view_topics`) are added. In Foxglove: *Open connection* →
*Foxglove WebSocket* → the URL, then *Import layout* →
``deploy/foxglove/lagr.json``.
"""

from __future__ import annotations

import argparse
import threading
import time
from collections.abc import Sequence

import foxglove
import zenoh

from bag.view_topics import ViewDeriver
from lagr.hosting.argtypes import port
from lagr.hosting.host import Host, HostError
from lagr.wire import messages


class Viewer(Host):
    """Forwards the robot's traffic to Foxglove."""

    name = "viewer"
    prog = "lagr view"

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--host", default="127.0.0.1", help="address the WebSocket server listens on "
                            "(default 127.0.0.1)")
        parser.add_argument("--port", type=port, default=8765, help="WebSocket port (default 8765; 0 picks a free one)")
        parser.add_argument("--keys", action="append", metavar="EXPR", help="forward only these key expressions "
                            "(repeatable; default <ns>/**)")

    def __init__(self, args: argparse.Namespace) -> None:
        super().__init__(args)
        if not 0 <= args.port < 65536:
            raise HostError(f"--port {args.port} is not a TCP port")
        self.deriver = ViewDeriver(self.keys)
        self.channels: dict[str, foxglove.Channel] = {}
        self.lock = threading.Lock()
        self.server = None
        self.forwarded = 0

    def setup(self) -> None:
        try:
            self.server = foxglove.start_server(name="lagr", host=self.args.host, port=self.args.port)
        except Exception as exc:
            raise HostError(f"cannot start the Foxglove server on {self.args.host}:{self.args.port}: {exc}") from None
        for expr in self.args.keys or [self.keys.everything()]:
            self.subscribe_raw(expr)
        self.log.info("Foxglove WebSocket server on ws://%s:%d", self.args.host, self.server.port)

    def subscribe_raw(self, expr: str) -> None:
        self._declared.append(self.session.declare_subscriber(expr, self._on_sample))

    def _channel(self, key: str, typename: str) -> foxglove.Channel:
        channel = self.channels.get(key)
        if channel is None:
            schema = foxglove.Schema(name=typename, encoding="ros2msg",
                                     data=messages.message_definition(typename).encode())
            channel = foxglove.Channel("/" + key, schema=schema, message_encoding="cdr", metadata={"zenoh_key": key})
            self.channels[key] = channel
        return channel

    def _on_sample(self, sample: zenoh.Sample) -> None:
        typename = messages.type_from_encoding(str(sample.encoding))
        if typename is None:
            self.count("untyped")
            return
        key, payload = str(sample.key_expr), sample.payload.to_bytes()
        stamp = int(self.clock.now() * 1e9) if self.args.clock == "sim" else time.time_ns()
        with self.lock:
            try:
                self._channel(key, typename).log(payload, log_time=stamp)
                for derived_key, derived_type, data in self.deriver.feed(key, typename, payload):
                    self._channel(derived_key, derived_type).log(data, log_time=stamp)
            except messages.DecodeError:
                self.count("unknown_type")
                return
            self.forwarded += 1

    def teardown(self) -> None:
        if self.server is not None:
            self.server.stop()

    def status_values(self) -> dict[str, object]:
        return {"forwarded": self.forwarded, "channels": len(self.channels),
                "port": int(self.server.port if self.server else self.args.port)}


def main(argv: Sequence[str] | None = None) -> int:
    return Viewer.main(argv)


if __name__ == "__main__":
    raise SystemExit(main())
