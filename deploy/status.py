"""``lagr status``: every running host's status, read through the declared schema (``lagr/wire/status.py``).

It listens on ``<ns>/**/status`` for a few seconds (every host publishes once a second) and prints each
host's fields and counters, typed; ``--json`` prints them as JSON for scripts. A sample that does not fit
the schema is counted and left out, never fatal. Exit code 0 when at least one host answered (or every
``--host`` asked for), 1 when none did, 3 when the router cannot be reached.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from collections.abc import Sequence

import zenoh

from lagr.hosting.argtypes import positive
from lagr.hosting.session import RouterUnreachable, SessionOptions, open_session
from lagr.wire import messages, status
from lagr.wire.keys import Keys

EXIT_UNREACHABLE = 3


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lagr status", description="Print every running host's status (fields and "
                                "counters, typed as lagr/wire/status.py declares them).")
    p.add_argument("--connect", default="tcp/127.0.0.1:7447", metavar="ENDPOINT",
                   help="the robot's Zenoh router (default tcp/127.0.0.1:7447)")
    p.add_argument("--ns", default=None, help="key namespace (default $LAGR_NS or lagr)")
    p.add_argument("--host", action="append", default=[], metavar="NAME",
                   help="only this host (e.g. planner, eye/left); repeat for more; waits for each")
    p.add_argument("--wait", type=positive, default=2.5, metavar="S",
                   help="seconds to listen (default 2.5: every host publishes once a second)")
    p.add_argument("--zenoh-config", default=None, metavar="FILE", help="a Zenoh JSON5 config (e.g. --secure's)")
    p.add_argument("--json", action="store_true", help="print JSON: {host: {fields: ..., counters: ...}}")
    return p


def collect(session: zenoh.Session, keys: Keys, wait_s: float, hosts: Sequence[str] = ()) -> tuple[dict, int]:
    """Each host's latest :class:`status.HostStatus` heard within ``wait_s`` (sooner once every one of
    ``hosts`` answered), and how many samples did not fit the schema."""
    latest: dict[str, status.HostStatus] = {}
    malformed = 0
    lock, all_heard = threading.Lock(), threading.Event()

    def on_status(sample: zenoh.Sample) -> None:
        nonlocal malformed
        try:
            got = status.from_message(messages.decode_sample(sample.payload.to_bytes(), str(sample.encoding),
                                                             status.ARRAY))
        except (messages.DecodeError, status.StatusError):
            with lock:
                malformed += 1
            return
        with lock:
            latest[got.host] = got
            if hosts and all(h in latest for h in hosts):
                all_heard.set()

    sub = session.declare_subscriber(keys.status_all(), on_status)
    try:
        all_heard.wait(wait_s)
    finally:
        sub.undeclare()
    with lock:
        return ({h: s for h, s in latest.items() if not hosts or h in hosts}, malformed)


def _text(value: object) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def render(found: dict[str, status.HostStatus]) -> str:
    lines = []
    for host in sorted(found):
        got = found[host]
        lines.append(f"{host}")
        for name, value in got.fields.items():
            lines.append(f"  {name:<28} {_text(value)}")
        nonzero = {k: v for k, v in got.counters.items() if v}
        if nonzero:
            lines.append("  counters: " + ", ".join(f"{k} {v}" for k, v in nonzero.items()))
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    keys = Keys.resolve(args.ns)
    try:
        session = open_session(SessionOptions(config_file=args.zenoh_config, connect=[args.connect],
                                              connect_timeout_s=5.0), "client")
    except RouterUnreachable as exc:
        print(f"lagr status: {exc}", file=sys.stderr)
        return EXIT_UNREACHABLE
    try:
        started = time.monotonic()
        found, malformed = collect(session, keys, args.wait, args.host)
    finally:
        session.close()
    if args.json:
        print(json.dumps({h: {"fields": s.fields, "counters": s.counters} for h, s in sorted(found.items())},
                         indent=1))
    else:
        print(render(found) if found else f"no host answered within {time.monotonic() - started:.1f} s "
              f"on {args.connect} (namespace {keys.ns})")
    if malformed:
        print(f"lagr status: {malformed} status sample(s) did not fit the schema and were left out", file=sys.stderr)
    missing = [h for h in args.host if h not in found]
    if missing:
        print(f"lagr status: no status from {', '.join(missing)}", file=sys.stderr)
    return 0 if found and not missing else 1


if __name__ == "__main__":
    raise SystemExit(main())
