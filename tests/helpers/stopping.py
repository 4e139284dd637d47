"""A child that must stop on SIGINT: when it does not, the failure carries every thread's stack."""

from __future__ import annotations

import signal
import subprocess
import sys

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


def interruptible(module: str) -> list[str]:
    """``python -X faulthandler -m module`` with Python's SIGINT handler installed whatever it inherits:
    a command started in the background by a non-interactive shell starts with SIGINT ignored, and a
    Python program (python-can's logger among them) then never sees it."""
    return [sys.executable, "-X", "faulthandler", "-c",
            "import runpy, signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
            f"sys.argv[0] = {module!r}; runpy.run_module({module!r}, run_name='__main__', alter_sys=True)"]
