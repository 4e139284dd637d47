"""Before ``lagr up`` listens: is its endpoint's port taken, and by a Zenoh router it could join instead?

Zenoh reports a taken port with its own source locations; the launcher asks first, so the user reads one
line that says what is there and what to do: join it (``--connect``) or pick another port.
"""

from __future__ import annotations

import socket

from lagr.hosting.session import RouterUnreachable, open_client

ZENOH_ANSWER_TIMEOUT_S = 2.0


def _host_port(endpoint: str) -> tuple[str, int] | None:
    """(host, port) of a ``tcp/`` or ``tls/`` endpoint, else None (the check does not apply)."""
    proto, _, address = endpoint.partition("/")
    if proto not in ("tcp", "tls") or ":" not in address:
        return None
    host, _, port = address.rpartition(":")
    try:
        return host.strip("[]"), int(port)
    except ValueError:
        return None


def port_taken(endpoint: str) -> bool:
    where = _host_port(endpoint)
    if where is None:
        return False
    family = socket.AF_INET6 if ":" in where[0] else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # a closed run's TIME_WAIT is no conflict
        try:
            probe.bind(where)
        except OSError:
            return True
    return False


def zenoh_answers(endpoint: str) -> bool:
    try:
        open_client(endpoint, timeout_s=ZENOH_ANSWER_TIMEOUT_S).close()
    except RouterUnreachable:
        return False
    return True


def conflict(endpoint: str) -> str | None:
    """A one-line explanation when ``endpoint`` cannot be listened on, else None."""
    if not port_taken(endpoint):
        return None
    if endpoint.startswith("tcp/") and zenoh_answers(endpoint):
        return (f"{endpoint} is in use by a Zenoh router already: join it with --connect {endpoint}, "
                "or choose another port (--router auto)")
    return f"{endpoint}: the port is in use (not by a Zenoh router that answers); choose another port (--router auto)"
