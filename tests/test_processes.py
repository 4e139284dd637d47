"""Hosts as real OS processes over a real ``lagr router`` on loopback."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
import zenoh

from deploy.processes import Child, python_module
from lagr.hosting.netutil import free_port, tcp_endpoint
from lagr.hosting.session import wait_for_subscribers
from lagr.wire import messages
from lagr.wire.keys import Keys
from tests.helpers.status import status_values

KEYS = Keys()


def _decode(sample, typename):
    return messages.decode_sample(sample.payload.to_bytes(), str(sample.encoding), typename)


@pytest.mark.scenario
def test_two_processes_exchange_messages_through_the_router(router, client, inbox):
    session = client()
    key = KEYS.bench("odom_exchange")
    sub = session.declare_subscriber(key, lambda s: inbox.add(_decode(s, "nav_msgs/msg/Odometry")))
    publisher = Child(python_module("tests.helpers.publisher", router, key, "50"), name="publisher")
    try:
        inbox.wait_for(lambda items: len(items) >= 50, timeout=30)
        assert publisher.proc.wait(timeout=10) == 0
    finally:
        publisher.stop()
        sub.undeclare()
    xs = [m.pose.pose.position.x for m in inbox.items]
    assert xs == [float(i) for i in range(50)]
    assert all(m.child_frame_id == "base_link" for m in inbox.items)
    assert messages.seconds(inbox.items[10].header.stamp) == pytest.approx(100.2)


def _publish_clock(publisher, t):
    publisher.put(messages.encode(messages.default("rosgraph_msgs/msg/Clock", clock=messages.time_msg(t))))


@pytest.mark.scenario
def test_host_follows_sim_clock_and_reports_a_backwards_jump(router, client, host_process, inbox):
    session = client()
    sub = session.declare_subscriber(KEYS.status("planner"), lambda s: inbox.add(status_values(s)))
    clock = session.declare_publisher(
        KEYS.clock(), encoding=zenoh.Encoding(messages.encoding_for("rosgraph_msgs/msg/Clock"))
    )
    child = host_process("planner_host", "--clock", "sim")
    assert wait_for_subscribers(clock)
    _publish_clock(clock, 500.0)
    status = inbox.wait_for(lambda items: next((s for s in items if s["time_s"] == 500.0), None))
    assert status["clock_epoch"] == 0
    clock.put(b"not a clock message")
    _publish_clock(clock, 20.0)  # a replay restarts
    status = inbox.wait_for(lambda items: next((s for s in items if s["clock_epoch"] == 1), None))
    assert status["time_s"] == 20.0
    assert status["clock_malformed"] == 1
    assert child.proc.poll() is None, "the host must survive the jump and the garbage"
    child.stop()
    assert "clock jumped back from 500.000 to 20.000" in child.text()
    sub.undeclare()
    clock.undeclare()


def _descendants(pid: int) -> set[int]:
    found, frontier = set(), [pid]
    while frontier:
        current = frontier.pop()
        try:
            tasks = os.listdir(f"/proc/{current}/task")
        except FileNotFoundError:
            continue
        for task in tasks:
            try:
                with open(f"/proc/{current}/task/{task}/children") as fh:
                    children = {int(c) for c in fh.read().split()}
            except FileNotFoundError:
                continue
            frontier += list(children - found)
            found |= children
    return found


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(") ")[1][0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.parametrize("module, args, name", [
    ("planner_host", (), "planner"),
    ("eye", ("--pair", "left"), "eye/left"),
    ("lowlevel", (), "lowlevel"),
    ("sim_bridge", (), "sim"),
])
@pytest.mark.scenario
def test_host_stops_on_sigterm_within_2s_and_drops_its_token(router, client, host_process, inbox, module, args, name):
    session = client()
    token_key = KEYS.alive(name)
    sub = session.liveliness().declare_subscriber(token_key, lambda s: inbox.add(s.kind), history=True)
    child = host_process(module, *args)
    inbox.wait_for(lambda items: zenoh.SampleKind.PUT in items)
    children = _descendants(child.proc.pid)
    start = time.monotonic()
    child.proc.send_signal(signal.SIGTERM)
    code = child.proc.wait(timeout=5)
    elapsed = time.monotonic() - start
    assert code == 0, child.text()
    assert elapsed < 2.0, f"took {elapsed:.2f} s to stop:\n{child.text()}"
    inbox.wait_for(lambda items: zenoh.SampleKind.DELETE in items, timeout=5)
    assert not [pid for pid in children if _alive(pid)], "left child processes behind"
    assert "stopped" in child.text()
    sub.undeclare()


@pytest.mark.scenario
def test_unreachable_router_is_one_clear_line():
    endpoint = tcp_endpoint(free_port())
    result = subprocess.run(
        python_module("lowlevel", "--connect", endpoint, "--connect-timeout", "0.5"),
        capture_output=True, text=True, timeout=30,
    )
    assert result.returncode == 3
    assert "Traceback" not in result.stderr
    assert f"cannot reach the Zenoh router at {endpoint}" in result.stderr


@pytest.mark.scenario
def test_bad_config_file_is_a_clear_error(tmp_path):
    path = tmp_path / "broken.json5"
    path.write_text("{mode: ")
    result = subprocess.run(
        [sys.executable, "-m", "eye", "--pair", "left", "--zenoh-config", str(path)],
        capture_output=True, text=True, timeout=30,
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "not valid JSON5" in result.stderr


@pytest.mark.scenario
def test_bad_namespace_is_a_clear_error():
    result = subprocess.run(python_module("planner_host", "--ns", "a*b"), capture_output=True, text=True, timeout=30)
    assert result.returncode == 2
    assert "invalid namespace" in result.stderr
    assert "Traceback" not in result.stderr

