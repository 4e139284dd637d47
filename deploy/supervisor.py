"""Keeping a set of host processes running: start, restart with back-off, stop.

The launcher hands the supervisor one :class:`HostSpec` per host. Each runs as
a :class:`~deploy.processes.Child` whose output lines go to ``emit`` with the
host's name in front. A host that exits while the supervisor still wants it is
started again after a back-off that doubles with each quick failure (0.5 s up
to 8 s, reset once the host has stayed up for 30 s), and every restart is
logged. :meth:`Supervisor.stop` signals every process group at once and
escalates to SIGKILL so the whole robot is down within the grace period.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from deploy.processes import Child, cpu_seconds

BACKOFF_FIRST_S = 0.5
BACKOFF_MAX_S = 8.0
STABLE_AFTER_S = 30.0


@dataclass
class HostSpec:
    """How to run one host: its name, its command, and whether to restart it."""

    name: str
    argv: list[str]
    restart: bool = True
    env: dict[str, str] = field(default_factory=dict)
    wrap: list[str] = field(default_factory=list)  # e.g. ["ip", "netns", "exec", "lagr-eye-left"]
    restart_argv: list[str] | None = None  # the command for a restart, when it differs (say, keep the map)


@dataclass
class _Running:
    spec: HostSpec
    child: Child
    started: float
    backoff_s: float = BACKOFF_FIRST_S
    restart_at: float | None = None
    restarts: int = 0


class Supervisor:
    """Runs and watches host processes; see the module docstring."""

    def __init__(self, emit: Callable[[str], None], poll_s: float = 0.1) -> None:
        self.emit = emit
        self.poll_s = poll_s
        self._hosts: dict[str, _Running] = {}
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        self._watcher: threading.Thread | None = None
        self.events: list[str] = []  # restarts and exits, for the summary

    def _line_printer(self, name: str) -> Callable[[str], None]:
        width = 9

        def print_line(line: str) -> None:
            self.emit(f"{name:<{width}}| {line.rstrip()}")

        return print_line

    def _spawn(self, spec: HostSpec, again: bool = False) -> Child:
        argv = spec.restart_argv if again and spec.restart_argv else spec.argv
        return Child(argv, env=spec.env, name=spec.name, on_line=self._line_printer(spec.name),
                     wrap=spec.wrap)

    def start(self, spec: HostSpec) -> Child:
        child = self._spawn(spec)
        with self._lock:
            self._hosts[spec.name] = _Running(spec, child, time.monotonic())
        if self._watcher is None:
            self._watcher = threading.Thread(target=self._watch, name="supervisor", daemon=True)
            self._watcher.start()
        return child

    def child(self, name: str) -> Child:
        with self._lock:
            return self._hosts[name].child

    def restarts(self, name: str) -> int:
        with self._lock:
            return self._hosts[name].restarts

    def peak_rss_mb(self) -> dict[str, float]:
        """Each running host's peak resident memory (VmHWM) so far, in MB (Linux)."""
        peaks = {}
        with self._lock:
            running = [(name, h.child.proc.pid) for name, h in self._hosts.items() if h.child.proc.poll() is None]
        for name, pid in running:
            try:
                with open(f"/proc/{pid}/status") as f:
                    for line in f:
                        if line.startswith("VmHWM:"):
                            peaks[name] = round(int(line.split()[1]) / 1024.0, 1)
            except (OSError, ValueError, IndexError):
                pass
        return peaks

    def cpu_seconds(self) -> dict[str, float]:
        """Each running host's CPU time so far (user + system), in seconds (Linux)."""
        with self._lock:
            running = [(name, h.child.proc.pid) for name, h in self._hosts.items() if h.child.proc.poll() is None]
        used = {}
        for name, pid in running:
            try:
                used[name] = cpu_seconds(pid)
            except (OSError, ValueError, IndexError):
                pass  # it exited meanwhile
        return used

    def names(self) -> list[str]:
        with self._lock:
            return list(self._hosts)

    def _note(self, text: str) -> None:
        self.events.append(text)
        self.emit(f"{'launcher':<9}| {text}")

    def _watch(self) -> None:
        while not self._stopping.wait(self.poll_s):
            now = time.monotonic()
            with self._lock:
                running = list(self._hosts.values())
            for host in running:
                if self._stopping.is_set():
                    return
                code = host.child.proc.poll()
                if code is None:
                    if now - host.started > STABLE_AFTER_S:
                        host.backoff_s = BACKOFF_FIRST_S
                    continue
                if not host.spec.restart:
                    continue
                if host.restart_at is None:
                    host.restart_at = now + host.backoff_s
                    self._note(f"{host.spec.name} exited with code {code}; restarting in {host.backoff_s:.1f} s")
                elif now >= host.restart_at:
                    host.child = self._spawn(host.spec, again=True)
                    host.started = now
                    host.restarts += 1
                    host.restart_at = None
                    host.backoff_s = min(BACKOFF_MAX_S, host.backoff_s * 2)
                    self._note(f"{host.spec.name} restarted (restart {host.restarts}, pid {host.child.proc.pid})")

    def stop(self, grace_s: float = 2.5, last: Sequence[str] = ()) -> dict[str, int | None]:
        """Stop every host within ``grace_s``: all at once, then those in ``last`` one by one, in order."""
        self._stopping.set()
        if self._watcher is not None:
            self._watcher.join(timeout=1.0)
        with self._lock:
            running = list(self._hosts.values())
        deadline = time.monotonic() + grace_s
        groups = [[h for h in running if h.spec.name not in last]]
        groups += [[h for h in running if h.spec.name == name] for name in last]
        for i, group in enumerate(groups):
            for host in group:
                host.child.signal(signal.SIGTERM)
            # The first group gets most of the time: hosts flush maps and files on the way out.
            share = 0.7 if i == 0 and len(groups) > 1 else 1.0 / max(1, len(groups) - i)
            until = time.monotonic() + (deadline - time.monotonic()) * share
            for host in group:
                try:
                    host.child.proc.wait(timeout=max(0.0, until - time.monotonic()))
                except Exception:
                    pass
        for host in running:
            if host.child.proc.poll() is None:
                host.child.signal(signal.SIGKILL)
                self._note(f"{host.spec.name} did not stop in {grace_s:g} s; killed")
        codes = {}
        for host in running:
            try:
                codes[host.spec.name] = host.child.proc.wait(timeout=2.0)
            except Exception:
                codes[host.spec.name] = None
            host.child._reader.join(timeout=0.5)
        return codes
