"""``--rt-priority``: a host's threads, Zenoh's among them, at a real-time priority.

The low-level host, started as its own process with ``--rt-priority``, has every
thread in SCHED_FIFO at that priority (read back from the kernel) and says so
in its status; without the right to it the host stops with a message that
names the capability; a bad value is a usage error.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from deploy.processes import python_module
from lagr.hosting import realtime
from tests.helpers.status import running_with_status

PRIORITY = 7


def _fifo_permitted() -> bool:
    probe = "import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))"
    return hasattr(os, "SCHED_FIFO") and subprocess.run([sys.executable, "-c", probe],
                                                        capture_output=True).returncode == 0


FIFO_PERMITTED = _fifo_permitted()  # tried, not judged from capabilities: a container may still refuse


def test_priority_values():
    assert realtime.parse_priority("0") == 0
    assert realtime.parse_priority("99") == 99
    for bad in ("-1", "100", "fifo", "1.5"):
        with pytest.raises(ValueError, match="0"):
            realtime.parse_priority(bad)


def test_zero_leaves_scheduling_alone():
    before = os.sched_getscheduler(0)
    realtime.set_priority(0)
    assert os.sched_getscheduler(0) == before


@pytest.mark.scenario
@pytest.mark.parametrize("value", ["100", "x"])
def test_bad_value_is_a_usage_error(value):
    result = subprocess.run(python_module("lowlevel", "--rt-priority", value, "--connect", "tcp/127.0.0.1:1"),
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "--rt-priority" in result.stderr and "99" in result.stderr


@pytest.mark.scenario
@pytest.mark.timeout(60)
@pytest.mark.skipif(not FIFO_PERMITTED, reason="this machine does not allow SCHED_FIFO")
def test_every_thread_runs_at_the_priority(router, client):
    args = ("--rt-priority", str(PRIORITY))
    with running_with_status(client(), router, "lowlevel", "lowlevel", *args) as (host, status):
        assert status["scheduling"] == f"fifo {PRIORITY}"
        threads = [int(t) for t in os.listdir(f"/proc/{host.proc.pid}/task")]
        assert len(threads) > 3  # Python's, Zenoh's runtime and the maths libraries'
        for tid in threads:
            assert os.sched_getscheduler(tid) == os.SCHED_FIFO, f"thread {tid} is not SCHED_FIFO"
            assert os.sched_getparam(tid).sched_priority == PRIORITY


@pytest.mark.timeout(60)
@pytest.mark.skipif(os.geteuid() != 0 or shutil.which("setpriv") is None,
                    reason="needs root and setpriv to take CAP_SYS_NICE away")
@pytest.mark.scenario
def test_not_permitted_stops_the_host_with_a_clear_message():
    # Root without CAP_SYS_NICE in its bounding set loses it on exec: as a user without the right.
    argv = ["setpriv", "--bounding-set=-sys_nice", "--inh-caps=-sys_nice",
            *python_module("lowlevel", "--rt-priority", str(PRIORITY), "--connect", "tcp/127.0.0.1:1")]
    result = subprocess.run(argv, capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "CAP_SYS_NICE" in result.stderr and f"priority {PRIORITY}" in result.stderr


@pytest.mark.scenario
@pytest.mark.timeout(60)
@pytest.mark.skipif(not FIFO_PERMITTED, reason="this machine does not allow SCHED_FIFO")
def test_reset_puts_every_thread_back():
    code = """
import os, threading
from lagr.hosting import realtime
stop = threading.Event()
before = threading.Thread(target=stop.wait); before.start()
realtime.set_priority(3)
after = threading.Thread(target=stop.wait); after.start()  # started at the priority: inherits it
tids = [int(t) for t in os.listdir("/proc/self/task")]
raised = {os.sched_getscheduler(t) == os.SCHED_FIFO and os.sched_getparam(t).sched_priority == 3 for t in tids}
realtime.reset()
back = {os.sched_getscheduler(t) == os.SCHED_OTHER for t in tids}
stop.set()
print(len(tids), raised, back)
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    assert result.stdout.split() == ["3", "{True}", "{True}"], result.stderr
