"""A child that must stop on SIGINT: when it does not, the failure carries every thread's stack."""

from __future__ import annotations

import signal
import subprocess

from deploy.processes import Child


def stopped(child: Child, timeout_s: float = 10.0) -> None:
    """``child`` (started as ``python -X faulthandler ...``) has exited after its SIGINT, within ``timeout_s``."""
    try:
        child.proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        child.proc.send_signal(signal.SIGABRT)  # faulthandler prints each thread's stack before the abort
        child.proc.wait(timeout=10)
        raise AssertionError(f"{child.name} did not stop within {timeout_s:g} s of SIGINT:\n"
                             + "".join(child.output[-120:])) from None
