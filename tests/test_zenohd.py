"""The shipped router config runs the official ``zenohd`` too.

zenohd is not a Python package; it is built from crates.io
(``cargo install zenohd --version 1.10.2``, some minutes of compiling).
Where it is not installed this test is skipped with that reason.
"""

from __future__ import annotations

import shutil
import threading

import pytest

from deploy.configs import config_for
from deploy.processes import Child
from lagr.hosting.netutil import free_port, tcp_endpoint
from lagr.hosting.session import open_client, wait_for_subscribers
from lagr.wire.keys import Keys

ZENOHD = shutil.which("zenohd")


@pytest.mark.skipif(ZENOHD is None, reason="zenohd not installed (cargo install zenohd --version 1.10.2)")
def test_zenohd_runs_the_shipped_router_config_and_routes_our_clients():
    endpoint = tcp_endpoint(free_port())
    # the port from the file is replaced so the test never clashes with a running router
    router = Child([ZENOHD, "-c", str(config_for("router")), "--cfg", f'listen/endpoints:["{endpoint}"]'],
                   name="zenohd")
    try:
        router.wait_for_line("Zenoh can be reached at", 30)
        a, b = open_client(endpoint), open_client(endpoint)
        got = threading.Event()
        key = Keys().bench("zenohd")
        sub = b.declare_subscriber(key, lambda s: got.set())
        pub = a.declare_publisher(key)
        assert wait_for_subscribers(pub)
        pub.put(b"hello")
        assert got.wait(5)
        sub.undeclare()
        pub.undeclare()
        a.close()
        b.close()
    finally:
        router.stop()
