"""``lagr status``: a running host's status read back typed through the schema; a sample that does not fit is
counted and left out; an unreachable router is one line and exit code 3."""

from __future__ import annotations

import json
import subprocess
import threading
import time

import pytest

from deploy.processes import router_process
from deploy.status import collect
from lagr.hosting.netutil import free_port, tcp_endpoint
from lagr.wire import messages, status
from lagr.wire.keys import Keys


def test_collect_reads_the_schema_and_counts_what_does_not_fit(router, client):
    keys = Keys("statuscmd")
    publisher = client()
    kv = messages.msg_class("diagnostic_msgs/msg/KeyValue")

    def array(pairs):
        return messages.encode(messages.default(status.ARRAY, status=[messages.default(
            "diagnostic_msgs/msg/DiagnosticStatus", name="planner", values=[kv(key=k, value=v) for k, v in pairs])]))

    reader = client()
    stop = time.monotonic() + 3.0

    def publish() -> None:
        while time.monotonic() < stop:
            publisher.put(keys.status("planner"), array([("at_goal", "true"), ("replans", "7")]),
                          encoding=messages.encoding_for(status.ARRAY))
            publisher.put(keys.status("planner"), array([("at_goal", "maybe")]),
                          encoding=messages.encoding_for(status.ARRAY))
            time.sleep(0.05)  # a publisher's pace, not a synchronisation

    thread = threading.Thread(target=publish)
    thread.start()
    try:
        found, malformed = collect(reader, keys, 2.0)
    finally:
        thread.join()
    assert found["planner"].fields == {"at_goal": True, "replans": 7}
    assert malformed > 0


@pytest.mark.scenario
@pytest.mark.timeout(60)
def test_lagr_status_prints_a_running_router_s_status_typed():
    with router_process() as endpoint:
        result = subprocess.run(["lagr", "status", "--connect", endpoint, "--host", "router", "--json",
                                 "--wait", "10"], capture_output=True, text=True, timeout=30)
    assert result.returncode == 0, result.stderr
    router = json.loads(result.stdout)["router"]
    assert isinstance(router["fields"]["pid"], int) and isinstance(router["fields"]["uptime_s"], float)
    assert router["fields"]["clock_offset"] == "unknown", "no low-level host answers its time exchanges"
    assert router["counters"]["malformed"] == 0


@pytest.mark.scenario
@pytest.mark.timeout(60)
def test_lagr_status_without_a_router_says_so_in_one_line():
    result = subprocess.run(["lagr", "status", "--connect", tcp_endpoint(free_port())], capture_output=True,
                            text=True, timeout=30)
    assert result.returncode == 3 and len(result.stderr.strip().splitlines()) == 1, result.stderr
