"""A host's Zenoh runtimes: the receive work runs where the socket's wake-up lands, and a
host that publishes from its subscriber's callback still gets everything through.

``lagr.session.RUNTIME_DEFAULT`` hands zenoh's receive pool over to its application
runtime (one thread woken a sample instead of two, docs/lowlevel.md Session 22). This
holds the shipped setting to a relay of 50 MB in 250 kB samples and of 20 000 small
ones in a lossless session, in a fresh process that reads the setting as a host does,
between a sender and a counter, each a process of its own.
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


@pytest.mark.timeout(150)
@pytest.mark.parametrize("size, count", [(250_000, 200), (1_000, 20_000)])
def test_a_callback_that_publishes_relays_every_sample_on_the_hosts_runtime(router, size, count):
    procs = []
    try:
        procs.append(counter := _helper("count", router, "test/relay/out", str(count)))
        procs.append(relay := _helper("relay", router, "test/relay/in", "test/relay/out"))
        procs.append(sender := _helper("send", router, "test/relay/in", str(count), str(size)))
        sender.stdin.write("go\n")
        sender.stdin.flush()
        # a fraction of a second when it works; stalled relays got 96 of 20 000 through in 35 s
        if not select.select([counter.stdout], [], [], 30)[0]:
            counter.stdin.close()  # it says how many it has
        got = counter.stdout.readline()
        assert int(got) == count, f"{got.strip()} of {count} samples of {size} bytes relayed in 30 s"
        print(f"{count} x {size} B sent in {sender.stdout.readline().strip()} s, all relayed")
        threads, _ = relay.communicate("", timeout=20)
        assert threads.split() and all(name.startswith("app-") for name in threads.split()), threads
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
            proc.wait(10)
