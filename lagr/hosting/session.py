"""Zenoh session set-up: a JSON5 file per host plus command-line overrides.

Multicast scouting is forced off whatever the file says: sessions only ever
reach the explicit endpoints they are given. When the router cannot be
reached in time, :func:`open_session` raises :class:`RouterUnreachable` with
a one-line message naming the endpoint, which the host prints and exits on.
"""

from __future__ import annotations

import argparse
import json
import re
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import json5
import zenoh

from lagr.hosting.argtypes import positive

DEFAULT_ROUTER = "tcp/127.0.0.1:7447"
MODES = ("client", "peer", "router")


# What every publisher of a lossless session does when a queue on the way is full: wait, where
# Zenoh's default drops the sample. A subscriber runs its handler on the receiving thread
# (``in_arrival_order``), so a slow handler holds up its link; once the router's queue and the
# sockets' buffers towards it are full, the default drops what does not fit (a handler stalled
# while 50 MB were sent lost 51-60 of 200 samples here, the buffers holding about 37 MB:
# ``tests/test_lossless.py``; at a mission's start, with a new link's buffers still small, an eye
# lost the clock tick after the first stereo pair, and the run took another course). In lock-step
# nothing may be lost, and the simulator waits for a slow host anyway. Free-running and on a robot
# a stalled observer (a recorder, a viewer on a slow link) must not hold up the control loop, so
# samples are dropped there. Set in the session's config, it covers every publisher the host
# declares, the CAN bus's included, and wins over what a publisher asks for; a config file's own
# ``qos.publication`` rules stay, but on the keys they share with it Zenoh 1.10 applied this one
# (a file's priority for ``a/**`` was not applied).
LOSSLESS_PUBLICATION = {"key_exprs": ["**"], "config": {"congestion_control": "block"}}



class SessionConfigError(ValueError):
    """A Zenoh config file or override that cannot be used."""


class RouterUnreachable(RuntimeError):
    """No router answered at the configured endpoints within the timeout."""


@dataclass
class SessionOptions:
    """What a host's command line says about its Zenoh session."""

    config_file: Path | None = None
    mode: str | None = None
    connect: list[str] = field(default_factory=list)
    listen: list[str] = field(default_factory=list)
    connect_timeout_s: float = 10.0
    # Every publisher of the session waits when a queue on the way is full instead of dropping
    # the sample (LOSSLESS_PUBLICATION); lock-step hosts are so.
    lossless: bool = False

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> SessionOptions:
        return cls(
            config_file=Path(args.zenoh_config) if args.zenoh_config else None,
            mode=args.mode,
            connect=list(args.connect or []),
            listen=list(args.listen or []),
            connect_timeout_s=args.connect_timeout,
        )


def add_session_arguments(parser: argparse.ArgumentParser, default_mode: str = "client") -> None:
    group = parser.add_argument_group("Zenoh session")
    group.add_argument(
        "--zenoh-config",
        metavar="FILE",
        help="JSON5 Zenoh config (see deploy/zenoh/); multicast scouting is always forced off",
    )
    group.add_argument(
        "--mode", choices=MODES, default=None, help=f"session mode (default {default_mode} unless the file says)"
    )
    group.add_argument(
        "--connect",
        action="append",
        metavar="ENDPOINT",
        help=f"endpoint to connect to, e.g. {DEFAULT_ROUTER} (repeatable)",
    )
    group.add_argument("--listen", action="append", metavar="ENDPOINT", help="endpoint to listen on (repeatable)")
    group.add_argument(
        "--connect-timeout",
        type=positive,
        default=10.0,
        metavar="S",
        help="seconds to wait for the router before giving up (default 10)",
    )


def load_config_file(path: Path) -> dict:
    try:
        text = path.read_text()
    except OSError as exc:
        raise SessionConfigError(f"{path}: cannot read Zenoh config: {exc.strerror}") from None
    try:
        data = json5.loads(text)
    except ValueError as exc:
        raise SessionConfigError(f"{path}: not valid JSON5: {exc}") from None
    if not isinstance(data, dict):
        raise SessionConfigError(f"{path}: a Zenoh config must be an object at the top level")
    return data


def build_config_dict(options: SessionOptions, default_mode: str = "client") -> dict:
    """The effective config as a plain dict (file, then overrides, then safety)."""
    data = load_config_file(options.config_file) if options.config_file else {}
    mode = options.mode or data.get("mode") or default_mode
    if mode not in MODES:
        raise SessionConfigError(f"Zenoh mode {mode!r} is not one of {', '.join(MODES)}")
    data["mode"] = mode
    connect = data.setdefault("connect", {})
    listen = data.setdefault("listen", {})
    if not isinstance(connect, dict) or not isinstance(listen, dict):
        raise SessionConfigError("Zenoh config: 'connect' and 'listen' must be objects")
    if options.connect:
        connect["endpoints"] = list(options.connect)
    if options.listen:
        listen["endpoints"] = list(options.listen)
    if mode == "client" and not connect.get("endpoints"):
        connect["endpoints"] = [DEFAULT_ROUTER]
    if mode == "router" and not listen.get("endpoints"):
        listen["endpoints"] = [DEFAULT_ROUTER]
    if mode != "router" and connect.get("endpoints"):
        connect["timeout_ms"] = int(options.connect_timeout_s * 1000)
        connect["exit_on_failure"] = True
    scouting = data.setdefault("scouting", {})
    if not isinstance(scouting, dict):
        raise SessionConfigError("Zenoh config: 'scouting' must be an object")
    multicast = scouting.setdefault("multicast", {})
    if not isinstance(multicast, dict):
        raise SessionConfigError("Zenoh config: 'scouting.multicast' must be an object")
    multicast["enabled"] = False  # never multicast, whatever the file says
    if options.lossless:
        qos = data.setdefault("qos", {})
        publication = qos.setdefault("publication", []) if isinstance(qos, dict) else None
        if not isinstance(publication, list):
            raise SessionConfigError("Zenoh config: 'qos.publication' must be a list")
        publication.append(LOSSLESS_PUBLICATION)
    return data


def zenoh_config(data: dict, options: SessionOptions) -> zenoh.Config:
    """``data`` (from :func:`build_config_dict`) as Zenoh's config; what Zenoh refuses, one line naming the file."""
    try:
        return zenoh.Config.from_json5(json.dumps(data))
    except Exception as exc:
        where = options.config_file or "command line"
        raise SessionConfigError(f"{where}: Zenoh rejected the config: {exc}") from None


def open_session(options: SessionOptions, default_mode: str = "client") -> zenoh.Session:
    """Open a session; raise RouterUnreachable naming the endpoints on failure."""
    data = build_config_dict(options, default_mode)
    config = zenoh_config(data, options)
    try:
        return zenoh.open(config)
    except zenoh.ZError as exc:
        endpoints = data.get("connect", {}).get("endpoints") or data.get("listen", {}).get("endpoints") or []
        where = ", ".join(map(str, endpoints)) or "(no endpoint)"
        if "address already in use" in str(exc).lower():
            listening = ", ".join(map(str, data.get("listen", {}).get("endpoints") or [])) or where
            raise RouterUnreachable(
                f"cannot listen on {listening}: the port is in use (another `lagr up` or router?); "
                "stop it, or choose another port (--listen, or lagr up --router auto)") from None
        if data["mode"] == "router" or "listen" in str(exc).lower() or "bind" in str(exc).lower():
            raise RouterUnreachable(
                f"cannot open Zenoh {data['mode']} session on {where}: {_first_line(exc)}") from None
        raise RouterUnreachable(
            f"cannot reach the Zenoh router at {where} within {options.connect_timeout_s:g} s"
            " (is `lagr router` running? use --connect to point elsewhere)"
        ) from None


def _first_line(exc: Exception) -> str:
    """Zenoh's error without the source locations it appends (`` at /path/file.rs:61.``)."""
    return re.sub(r" at \S+\.rs:\d+\.?", "", str(exc)).strip()


def open_client(endpoints: list[str] | str, timeout_s: float = 10.0) -> zenoh.Session:
    """A plain client session on explicit endpoints, for tools and tests."""
    if isinstance(endpoints, str):
        endpoints = [endpoints]
    return open_session(SessionOptions(connect=list(endpoints), connect_timeout_s=timeout_s), "client")


def wait_for_subscribers(publisher: zenoh.Publisher, timeout_s: float = 10.0) -> bool:
    """Block until some subscriber matches ``publisher``; False on timeout."""
    matched = threading.Event()
    listener = publisher.declare_matching_listener(lambda status: status.matching and matched.set())
    try:
        if publisher.matching_status.matching:
            return True
        return matched.wait(timeout_s)
    finally:
        listener.undeclare()


def in_arrival_order(callback: Callable[[zenoh.Sample], Any]) -> zenoh.handlers.Callback:
    """``callback`` as a subscriber handler that runs on the thread the samples arrive on.

    zenoh-python gives every plain-callable subscriber a Python thread of its own, so a
    host's clock ticks, commands and CAN frames, sent in one order on one link, reached
    their handlers in whatever order those threads ran: the low-level host heard a
    command stamped 2.9 s while its clock still said 2.88 s, or 0.4 s after it was
    sent, and lock-step runs were not repeatable. Run on the receiving thread, the
    handlers of one session see one link's samples in the order they came. A handler
    so run holds up that link's later samples, so it must not wait on anything the
    link would bring (a query's reply, a clock tick).
    """
    return zenoh.handlers.Callback(callback, indirect=False)

