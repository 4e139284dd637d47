"""Stop signals never deadlock a process (``lagr.hosting.signals``), and a host stops on one.

A handler that set a ``threading.Event`` itself could interrupt the main thread while it held
that event's lock, and wait for it for ever (a simulator can hang so); the same storm
of signals against such a handler failed five runs in five (hung or killed by a RecursionError
of nested handlers), against none with ``stop_on_signals``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from deploy.processes import Child, python_module

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.scenario
@pytest.mark.timeout(60)
def test_a_storm_of_stop_signals_while_the_main_thread_holds_the_events_lock_deadlocks_nothing():
    proc = subprocess.Popen([sys.executable, "-m", "tests.helpers.signal_storm", "1.5"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        sent, end = 0, time.monotonic() + 1.0
        while time.monotonic() < end and proc.poll() is None:
            os.kill(proc.pid, signal.SIGTERM)
            sent += 1
            time.sleep(0.001)  # the storm's pace, not a wait for anything
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    assert proc.returncode == 0, f"exit {proc.returncode} after {sent} signals: {err[-2000:]}"
    calls = int(out.split()[-1])
    assert out.split()[0] == "stopped" and 0 < calls <= sent


@pytest.mark.scenario
@pytest.mark.timeout(60)
def test_a_host_stops_cleanly_on_a_pair_of_sigterms(router):
    host = Child(python_module("lowlevel", "--connect", router, "--clock", "wall"), name="lowlevel")
    host.wait_for_line("started", 30)
    host.proc.send_signal(signal.SIGTERM)
    host.proc.send_signal(signal.SIGTERM)
    assert host.proc.wait(20) == 0
