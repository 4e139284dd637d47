"""Starting and stopping host processes: the router and any ``python -m`` host.

Used by the launcher, the benchmarks and the tests alike, so they all start
processes the same way: a new process group per child (so a stop reaches its
children too), readiness read from a line the child prints, and a stop that
escalates from SIGTERM to SIGKILL after a grace period.
"""

from __future__ import annotations

import ctypes
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

from lagr.hosting.netutil import free_port, tcp_endpoint

READY_MARK = "lagr router: listening on"


class ProcessStartError(RuntimeError):
    """A child exited or stayed silent before it was ready."""


PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    # Runs in the child between fork and exec: if the launcher is killed outright
    # (SIGKILL, OOM), the kernel sends the child SIGTERM instead of orphaning it.
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


class Child:
    """A child process whose stdout lines are read on a thread.

    ``on_line`` is called with every line as it arrives (the launcher prefixes
    and prints them); the lines are kept as well for :meth:`text`.
    """

    def __init__(self, argv: Sequence[str], env: dict[str, str] | None = None, name: str = "",
                 on_line: Callable[[str], None] | None = None, wrap: Sequence[str] = ()) -> None:
        self.argv = list(argv)
        self.name = name or " ".join(argv[:3])
        self.lines: queue.Queue[str] = queue.Queue()
        self.output: list[str] = []
        self.on_line = on_line
        self.proc = subprocess.Popen(
            [*wrap, *self.argv],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env={**os.environ, **(env or {})},
            start_new_session=True,
            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
        )
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.output.append(line)
            self.lines.put(line)
            if self.on_line is not None:
                try:
                    self.on_line(line)
                except Exception:  # printing must never stop the reader
                    pass

    def wait_for_line(self, mark: str, timeout_s: float) -> str:
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise ProcessStartError(f"{self.name}: no {mark!r} within {timeout_s:g} s:\n{self.text()}")
            try:
                line = self.lines.get(timeout=min(remaining, 0.1))
            except queue.Empty:
                if self.proc.poll() is not None and self.lines.empty():
                    self._reader.join(timeout=1.0)
                    raise ProcessStartError(
                        f"{self.name}: exited with {self.proc.returncode} before {mark!r}:\n{self.text()}"
                    ) from None
                continue
            if mark in line:
                return line

    def text(self) -> str:
        return "".join(self.output)

    def signal(self, sig: int = signal.SIGTERM) -> None:
        """Send ``sig`` to the child's whole process group (if it still runs)."""
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, sig)
            except (ProcessLookupError, PermissionError):
                pass

    def stop(self, grace_s: float = 3.0) -> int:
        """SIGTERM the process group, then SIGKILL after ``grace_s``."""
        self.signal(signal.SIGTERM)
        try:
            self.proc.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            self.signal(signal.SIGKILL)
            self.proc.wait(timeout=5.0)
        self._reader.join(timeout=1.0)
        return self.proc.returncode


def _stat_cpu_seconds(stat: str) -> float:
    """User + system CPU seconds from the text of a ``/proc/.../stat`` file."""
    fields = stat.rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    """CPU time (user + system) process ``pid`` has used so far, in seconds (Linux /proc); OSError if gone."""
    with open(f"/proc/{pid}/stat") as f:
        return _stat_cpu_seconds(f.read())


def python_module(module: str, *args: str) -> list[str]:
    return [sys.executable, "-m", module, *args]


@contextmanager
def router_process(port: int | None = None, timeout_s: float = 15.0, args: Sequence[str] = ()) -> Iterator[str]:
    """A ``lagr router`` on a free loopback port (with ``args``, such as ``--rt-priority``); yields its endpoint."""
    endpoint = tcp_endpoint(port or free_port())
    child = Child(python_module("deploy.router", "--listen", endpoint, *args), name="router")
    try:
        child.wait_for_line(READY_MARK, timeout_s)
        yield endpoint
    finally:
        child.stop()
