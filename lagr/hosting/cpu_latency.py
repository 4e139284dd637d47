"""How soon an idle core must wake: a host's request to the kernel's CPU latency QoS.

A core with nothing to do goes to sleep, and the deeper it sleeps the longer it
takes to wake when a command or a CAN frame arrives: tens to hundreds of
microseconds from a deep C-state on a robot's computer, and on a virtual
machine whose idle cores halt, as long as the hypervisor takes to run the
core again — milliseconds while it is busy elsewhere. ``--cpu-latency-us N``
asks Linux to keep every core's wake-up within N µs for as long as the host
runs, the real-time tools' way (cyclictest holds the same request): the host
opens ``/dev/cpu_dma_latency``, writes N and keeps the file open; the kernel
drops the request when the file closes, however the host ends. 0 keeps idle
cores polling rather than sleeping, which costs power and heat: a request
for a computer that controls a vehicle, not for a laptop on battery.

The request is the whole machine's (every core, whichever process asked),
so one host asking is enough for all on that computer. Opening the device
needs root, or write access given by a udev rule
(``deploy/udev/99-lagr-cpu-latency.rules``); a host that asked and cannot
have it stops with a clear message rather than run slower than its operator
believes. docs/deployment.md (real-time priority) has what it buys here.
"""

from __future__ import annotations

import os
import struct

DEVICE = "/dev/cpu_dma_latency"
MAX_US = 2_000_000_000  # the kernel's own "no limit" (PM_QOS_DEFAULT_VALUE)
_VALUE = struct.Struct("=i")  # the device takes and gives a native 32-bit integer


class CpuLatencyError(RuntimeError):
    """The CPU latency request could not be made."""


def parse_latency_us(text: str) -> int:
    """A ``--cpu-latency-us`` value: whole microseconds from 0 (idle cores poll)."""
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"expected whole microseconds from 0 to {MAX_US}, got {text!r}") from None
    if not _in_range(value):
        raise ValueError(f"expected whole microseconds from 0 to {MAX_US}, got {value}")
    return value


def _in_range(latency_us: int) -> bool:
    return 0 <= latency_us <= MAX_US


class CpuLatencyRequest:
    """A request in force while this object's file is open; :meth:`release` (or the process's end) drops it."""

    def __init__(self, latency_us: int, fd: int) -> None:
        self.latency_us = latency_us
        self._fd: int | None = fd

    @property
    def held(self) -> bool:
        return self._fd is not None

    def release(self) -> None:
        if self._fd is not None:
            fd, self._fd = self._fd, None
            os.close(fd)


def request(latency_us: int, device: str = DEVICE) -> CpuLatencyRequest:
    """Ask for every core to wake within ``latency_us`` µs until the request is released."""
    if not _in_range(latency_us):
        raise CpuLatencyError(f"a CPU latency of {latency_us} µs is outside 0..{MAX_US}")
    try:
        fd = os.open(device, os.O_WRONLY | os.O_CLOEXEC)
    except FileNotFoundError:
        raise CpuLatencyError(
            f"cannot ask for a CPU latency: {device} does not exist (a kernel without CPU latency QoS, "
            "or not Linux); leave out --cpu-latency-us") from None
    except PermissionError:
        raise CpuLatencyError(
            f"cannot ask for a CPU latency: opening {device} is not permitted. It needs root, or write "
            "access from a udev rule (deploy/udev/99-lagr-cpu-latency.rules; Docker: devices: "
            f"[{device}]); or leave out --cpu-latency-us") from None
    try:
        os.write(fd, _VALUE.pack(latency_us))
    except OSError as exc:
        os.close(fd)
        raise CpuLatencyError(f"cannot ask for a CPU latency of {latency_us} µs: {exc}") from None
    return CpuLatencyRequest(latency_us, fd)


def permitted(device: str = DEVICE) -> bool:
    """Whether this process may make a request (tried with one that asks for nothing)."""
    try:
        request(MAX_US, device).release()
    except CpuLatencyError:
        return False
    return True


def current_us(device: str = DEVICE) -> int | None:
    """The latency the kernel now keeps to (the smallest request in force), or None if it cannot be read."""
    try:
        with open(device, "rb") as file:
            data = file.read(_VALUE.size)
    except OSError:
        return None
    return _VALUE.unpack(data)[0] if len(data) == _VALUE.size else None
