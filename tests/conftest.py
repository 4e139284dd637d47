"""Shared fixtures: a real Zenoh router on a free loopback port (in this process),
client sessions that are always closed, and host processes that are always stopped.

A test that starts a process must be marked ``scenario``: the quick subset
(``-m "not scenario"``) starts none, and here any attempt fails the test.
"""

from __future__ import annotations

import os

# Before numpy loads: the tests render and match images in this process, and BLAS's worker
# threads would spin a core the host processes (which pin it so in their __main__) need.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import subprocess
import threading
from collections.abc import Iterator

import pytest

from deploy.processes import Child, python_module
from lagr.hosting.netutil import free_port, tcp_endpoint
from lagr.hosting.session import SessionOptions, open_client, open_session
from tests.helpers.cul_de_sac import cul_de_sac_mission


@pytest.fixture(scope="session")
def feedback_mission(tmp_path_factory) -> dict:
    """The summary of the cul-de-sac in feedback mode (lock-step, seed 0), run once for every test that needs it."""
    return cul_de_sac_mission(tmp_path_factory.mktemp("cul_de_sac_feedback"), "feedback", "--timeout", "240")


# The test being set up, run or torn down, and whether it may start processes: set before any of
# its fixtures (a module's included) are made.
_running: dict[str, object] = {"test": None, "scenario": True}
_popen_init = subprocess.Popen.__init__


def _popen_only_in_scenarios(self, args, *rest, **kwargs):
    if not _running["scenario"]:
        raise AssertionError(f"{_running['test']} starts a process ({args!r}): mark it scenario")
    _popen_init(self, args, *rest, **kwargs)


subprocess.Popen.__init__ = _popen_only_in_scenarios


def pytest_collection_finish(session) -> None:
    """Build the hiroz client the ROS 2 tests look through before any test's time limit runs: a cold build
    takes minutes (cached outside the checkout, later runs take a second)."""
    if any(item.path.name == "test_ros2.py" for item in session.items):
        from tests.helpers.ros2_probe import probe_binary

        reporter = session.config.pluginmanager.get_plugin("terminalreporter")
        if reporter is not None:
            reporter.write_line("building the hiroz ROS 2 test client (tests/ros2_client/build.sh; minutes the "
                                "first time, cached after)")
        try:
            probe_binary()
        except Exception as exc:  # the ROS 2 tests' fixture reports it, as their failure
            if reporter is not None:
                reporter.write_line(f"the hiroz client did not build: {exc}")


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item) -> None:
    _running.update(test=item.nodeid, scenario=item.get_closest_marker("scenario") is not None)


@pytest.fixture
def router() -> Iterator[str]:
    """A Zenoh router session in this process, listening on a free loopback port; its endpoint."""
    endpoint = tcp_endpoint(free_port())
    session = open_session(SessionOptions(mode="router", listen=[endpoint]), "router")
    try:
        yield endpoint
    finally:
        session.close()


@pytest.fixture
def client(router: str):
    sessions = []

    def make():
        session = open_client(router)
        sessions.append(session)
        return session

    yield make
    for session in sessions:
        session.close()


@pytest.fixture
def host_process(router: str):
    """Start ``python -m MODULE ARGS --connect <router>``; waits for 'started'."""
    children: list[Child] = []

    def start(module: str, *args: str, wait: bool = True) -> Child:
        child = Child(python_module(module, *args, "--connect", router), name=module)
        children.append(child)
        if wait:
            child.wait_for_line("started", 20)
        return child

    yield start
    for child in children:
        child.stop()


class Inbox:
    """Collects decoded samples and wakes a waiter when enough arrived."""

    def __init__(self) -> None:
        self.items: list = []
        self._cond = threading.Condition()

    def add(self, item) -> None:
        with self._cond:
            self.items.append(item)
            self._cond.notify_all()

    def wait_for(self, predicate, timeout: float = 10.0):
        """Wait until ``predicate(items)`` is truthy; return its value."""
        with self._cond:
            result = self._cond.wait_for(lambda: predicate(self.items), timeout)
        if not result:
            raise AssertionError(f"timed out after {timeout} s; got {len(self.items)} items")
        return result


@pytest.fixture
def inbox() -> Inbox:
    return Inbox()
