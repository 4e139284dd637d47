"""A host that publishes from its subscriber's callback in a lossless session (a lock-step
host's, whose puts wait when a queue is full) still gets everything through: a relay of
50 MB in 250 kB samples and of 20 000 small ones, between a sender and a counter, each a
process of its own.
"""

from __future__ import annotations

import os
import select
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _helper(*args: str) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-m", "tests.helpers.relay", *args], cwd=ROOT,
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    return proc


def _relay(router: str, size: int, count: int, wait_s: float) -> int:
    """Samples the counter got through a lossless relay."""
    procs = []
    try:
        procs.append(counter := _helper("count", router, "test/relay/out", str(count)))
        procs.append(relay := _helper("relay", router, "test/relay/in", "test/relay/out"))
        procs.append(sender := _helper("send", router, "test/relay/in", str(count), str(size)))
        sender.stdin.write("go\n")
        sender.stdin.flush()
        if not select.select([counter.stdout], [], [], wait_s)[0]:
            counter.stdin.close()  # it says how many it has
        got = int(counter.stdout.readline())
        relay.communicate("", timeout=20)
        return got
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
            proc.wait(10)


@pytest.mark.scenario
@pytest.mark.timeout(150)
@pytest.mark.parametrize("size, count", [(250_000, 200), (1_000, 20_000)])
def test_a_lossless_callback_that_publishes_relays_every_sample(router, size, count):
    got = _relay(router, size, count, wait_s=30)
    assert got == count, f"{got} of {count} samples of {size} bytes relayed in 30 s"
