"""Loopback helpers for tools and tests: free ports and endpoint strings."""

from __future__ import annotations

import socket

LOOPBACK = "127.0.0.1"


def free_port(host: str = LOOPBACK) -> int:
    """A TCP port that was free a moment ago on ``host``."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        return sock.getsockname()[1]


def tcp_endpoint(port: int, host: str = LOOPBACK) -> str:
    return f"tcp/{host}:{port}"
