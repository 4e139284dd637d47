"""A host's Zenoh runtimes: where its receive work runs, and that a host that publishes from
its subscriber's callback in a lossless session still gets everything through.

``lagr.session.RUNTIME_DEFAULT`` hands zenoh's receive pool over to its application
runtime (one thread woken a sample instead of two, docs/lowlevel.md Session 22) in a
free-running session; a lossless one (a lock-step host's, whose puts wait) keeps zenoh's
default, where a relay republishing from its callback never stalled (with the handover it
did, once in a CI run). This holds a lossless relay of 50 MB in 250 kB samples and of
20 000 small ones, in a fresh process that reads the setting as a host does, between a
sender and a counter, each a process of its own; and checks where a free-running one's
callback runs.
"""

from __future__ import annotations

import os
import select
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _helper(*args: str) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if k != "ZENOH_RUNTIME"}  # the host's default, not the user's
    if os.environ.get("RELAY_RUNTIME"):  # to compare another setting by hand
        env["ZENOH_RUNTIME"] = os.environ["RELAY_RUNTIME"]
    proc = subprocess.Popen([sys.executable, "-m", "tests.helpers.relay", *args], cwd=ROOT, env=env,
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    return proc


def _relay(router: str, kind: str, size: int, count: int, wait_s: float) -> tuple[int, list[str]]:
    """Samples the counter got through a relay of ``kind``, and the threads the relay's callback ran on."""
    procs = []
    try:
        procs.append(counter := _helper("count", router, "test/relay/out", str(count)))
        procs.append(relay := _helper("relay", router, "test/relay/in", "test/relay/out", kind))
        procs.append(sender := _helper("send", router, "test/relay/in", str(count), str(size)))
        sender.stdin.write("go\n")
        sender.stdin.flush()
        if not select.select([counter.stdout], [], [], wait_s)[0]:
            counter.stdin.close()  # it says how many it has
        got = int(counter.stdout.readline())
        threads, _ = relay.communicate("", timeout=20)
        return got, threads.split()
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
            proc.wait(10)


@pytest.mark.timeout(150)
@pytest.mark.parametrize("size, count", [(250_000, 200), (1_000, 20_000)])
def test_a_lossless_callback_that_publishes_relays_every_sample_on_zenohs_own_receive_pool(router, size, count):
    # a fraction of a second when it works; stalled relays got 96 of 20 000 through in 35 s
    got, threads = _relay(router, "lossless", size, count, wait_s=30)
    assert got == count, f"{got} of {count} samples of {size} bytes relayed in 30 s"
    if not os.environ.get("RELAY_RUNTIME"):
        assert threads and all(name.startswith("rx-") for name in threads), threads


@pytest.mark.timeout(60)
def test_a_free_running_hosts_callbacks_run_on_the_thread_the_socket_wakes(router):
    got, threads = _relay(router, "free", 1_000, 1_000, wait_s=10)
    assert got > 0, "the free-running relay got samples through"  # its puts may drop, by design
    if not os.environ.get("RELAY_RUNTIME"):
        assert threads and all(name.startswith("app-") for name in threads), threads
