"""A lock-step host holds the simulator at its first tick until its rate loops have started.

Each host is its own process on a real router; the test plays the simulator's part: it waits
for the host to join, sends the first clock tick, and reads the host's answer. The answer
must come only once the host's loop has started, so it names the loop's first slot after the
tick — in every run, however late the host's thread came up. (Before, the host answered
"the next tick" at once, and sim time ran on while its loop started: a tick or ten later
from run to run, and the same mission took another course now and then;
docs/architecture.md#repeatable-runs.)
"""

from __future__ import annotations

import queue

import pytest

from deploy.processes import Child, python_module
from lagr.wire import messages
from lagr.wire.keys import Keys

KEYS = Keys()
TICK_TYPE = "lagr_msgs/msg/LockstepTick"
FIRST_TICK_NS = 10_000_000

# host name, its command, and the slot its loop needs after the first tick (0.01 s)
HOSTS = [
    ("lowlevel", ("lowlevel",), 20_000_000),  # the 50 Hz tick: x.x0, x.x2, ...
    ("planner", ("planner_host", "--control", "feedback", "--fresh-map"), 110_000_000),  # runs at 0.01, then 0.11
    ("eye/left", ("eye", "--pair", "left"), 50_000_000),  # polls at 20 Hz
]


@pytest.mark.scenario
@pytest.mark.timeout(90)
@pytest.mark.parametrize("name, command, first_need_ns", HOSTS, ids=[h[0] for h in HOSTS])
def test_a_lockstep_host_answers_the_first_tick_only_once_its_loop_has_started(
        router, client, tmp_path, name, command, first_need_ns):
    session = client()
    joined: queue.Queue = queue.Queue()
    answers: queue.Queue = queue.Queue()
    session.liveliness().declare_subscriber(KEYS.lockstep_member(name), joined.put, history=True)
    session.declare_subscriber(KEYS.lockstep_done(name), lambda s: answers.put(
        messages.decode_sample(s.payload.to_bytes(), str(s.encoding), TICK_TYPE)))
    clock = session.declare_publisher(KEYS.clock())
    extra = ("--map-file", str(tmp_path / "map.npz")) if name == "planner" else ()
    host = Child(python_module(*command, *extra, "--connect", router, "--clock", "sim", "--lockstep"), name=name)
    try:
        try:
            joined.get(timeout=60)  # its member token: the host is set up and waits for the clock
        except queue.Empty:
            raise AssertionError(f"{name} never joined:\n{host.text()[-2000:]}") from None
        assert answers.empty(), "no answer before the first tick"
        clock.put(messages.encode(messages.default("rosgraph_msgs/msg/Clock", clock=messages.time_msg(0.01))),
                  encoding=messages.encoding_for("rosgraph_msgs/msg/Clock"))
        first = answers.get(timeout=20)
        assert (first.tick, first.next) == (FIRST_TICK_NS, first_need_ns), (first.tick, first.next)
    finally:
        host.stop()
    assert "Traceback" not in host.text(), host.text()[-2000:]
