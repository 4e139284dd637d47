"""The launcher's terminal: host log lines plus one live progress line.

On a terminal the progress line is redrawn in place and log lines are printed
above it; when the output is a file or a pipe (CI, tests) the progress line
is printed as an ordinary line every ``plain_period_s`` instead.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import TextIO


class Console:
    def __init__(self, stream: TextIO | None = None, quiet: bool = False, plain_period_s: float = 10.0) -> None:
        self.stream = stream or sys.stdout
        self.quiet = quiet
        self.live = self.stream.isatty()
        self.plain_period_s = plain_period_s
        self._lock = threading.Lock()
        self._progress = ""
        self._last_plain = -float("inf")

    def log(self, line: str) -> None:
        """A host's or the launcher's log line (hidden with ``--quiet``)."""
        if self.quiet:
            return
        self._write_line(line)

    def say(self, line: str) -> None:
        """A line the user sees even with ``--quiet`` (outcome, summary, errors)."""
        self._write_line(line)

    def _write_line(self, line: str) -> None:
        with self._lock:
            if self.live and self._progress:
                self.stream.write("\r\033[K" + line + "\n" + self._progress)
            else:
                self.stream.write(line + "\n")
            self.stream.flush()

    def progress(self, text: str) -> None:
        if self.quiet:
            return
        with self._lock:
            if self.live:
                self._progress = text
                self.stream.write("\r\033[K" + text)
                self.stream.flush()
                return
        now = time.monotonic()
        if now - self._last_plain >= self.plain_period_s:
            self._last_plain = now
            self._write_line("progress | " + text)

    def end_progress(self) -> None:
        with self._lock:
            if self.live and self._progress:
                self.stream.write("\n")
                self.stream.flush()
            self._progress = ""
