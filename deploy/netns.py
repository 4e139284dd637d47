"""A private network for the robot's hosts: one Linux network namespace each.

:class:`NetnsLab` makes a hub namespace holding a bridge, and for every member
(``router``, ``sim``, ``lowlevel``, ``eye-left``, ...) a namespace of its own
joined to the bridge by a veth pair, with loopback up and one address on a
private /24 (10.77.0.0/24 unless told otherwise). Nothing is added to the
machine's own namespace, so the hosts talk across real network interfaces and
can reach nothing but each other. Everything is removed on exit, and
:func:`remove_stale` clears what a killed run left.

Needs root and ``ip`` (iproute2). Run a command inside a member with
``lab.wrap(member) + argv`` (``ip netns exec NS ...``).
"""

from __future__ import annotations

import ipaddress
import os
import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass, field

DEFAULT_SUBNET = "10.77.0.0/24"
FIRST_HOST = 10


class NetnsError(RuntimeError):
    """The namespaces cannot be made here; the message says why."""


def unavailable_reason() -> str | None:
    """Why the harness cannot run on this machine, or None if it can."""
    if os.geteuid() != 0:
        return "network namespaces need root"
    if shutil.which("ip") is None:
        return "the ip command (iproute2) is missing"
    probe = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True)
    if probe.returncode != 0:
        return f"ip netns does not work here: {probe.stderr.strip()}"
    return None


def _ip(*args: str) -> None:
    result = subprocess.run(["ip", *args], capture_output=True, text=True)
    if result.returncode != 0:
        raise NetnsError(f"ip {' '.join(args)}: {result.stderr.strip()}")


def namespace_names() -> list[str]:
    out = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    return [line.split()[0] for line in out.splitlines() if line.strip()]


def member_name(member: str) -> str:
    """A host name (``eye/left``) as a namespace member name (``eye-left``)."""
    return member.replace("/", "-")


@dataclass
class NetnsLab:
    """See the module docstring. Use as a context manager."""

    members: Sequence[str]
    prefix: str = field(default_factory=lambda: f"lagr{os.getpid() % 100000}")
    subnet: str = DEFAULT_SUBNET

    def __post_init__(self) -> None:
        self.members = [member_name(m) for m in self.members]
        net = ipaddress.ip_network(self.subnet)
        if not net.is_private:
            raise NetnsError(f"{self.subnet} is not a private subnet")
        hosts = list(net.hosts())
        if len(self.members) + FIRST_HOST > len(hosts):
            raise NetnsError(f"{self.subnet} is too small for {len(self.members)} members")
        self.addresses = {m: str(hosts[FIRST_HOST - 1 + i]) for i, m in enumerate(self.members)}
        self.prefix_len = net.prefixlen
        self.hub = f"{self.prefix}-hub"
        self._made: list[str] = []

    def namespace(self, member: str) -> str:
        return f"{self.prefix}-{member_name(member)}"

    def address(self, member: str) -> str:
        return self.addresses[member_name(member)]

    def wrap(self, member: str) -> list[str]:
        return ["ip", "netns", "exec", self.namespace(member)]

    def create(self) -> NetnsLab:
        reason = unavailable_reason()
        if reason:
            raise NetnsError(reason)
        try:
            self._add(self.hub)
            _ip("-n", self.hub, "link", "add", "br0", "type", "bridge")
            _ip("-n", self.hub, "link", "set", "br0", "up")
            for i, member in enumerate(self.members):
                ns = self.namespace(member)
                self._add(ns)
                port = f"p{i}"
                _ip("-n", self.hub, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", ns)
                _ip("-n", self.hub, "link", "set", port, "master", "br0", "up")
                _ip("-n", ns, "addr", "add", f"{self.addresses[member]}/{self.prefix_len}", "dev", "eth0")
                _ip("-n", ns, "link", "set", "eth0", "up")
                _ip("-n", ns, "link", "set", "lo", "up")
        except NetnsError:
            self.remove()
            raise
        return self

    def _add(self, ns: str) -> None:
        if ns in namespace_names():
            _ip("netns", "del", ns)  # left by a run that was killed
        _ip("netns", "add", ns)
        self._made.append(ns)

    def remove(self) -> None:
        for ns in reversed(self._made):
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)
        self._made.clear()

    def __enter__(self) -> NetnsLab:
        return self.create()

    def __exit__(self, *exc) -> None:
        self.remove()


