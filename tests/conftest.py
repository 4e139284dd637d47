"""Shared fixtures: a real ``lagr router`` on a free loopback port, client
sessions that are always closed, and host processes that are always stopped."""

from __future__ import annotations

import os

# Before numpy loads: the tests render and match images in this process, and BLAS's worker
# threads would spin a core the host processes (which pin it so in their __main__) need.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import threading
from collections.abc import Iterator

import pytest

from deploy.processes import Child, python_module, router_process
from lagr.session import open_client
from tests.helpers.cul_de_sac import cul_de_sac_mission


@pytest.fixture(scope="session")
def feedback_mission(tmp_path_factory) -> dict:
    """The summary of the cul-de-sac in feedback mode (lock-step, seed 0), run once for every test that needs it."""
    return cul_de_sac_mission(tmp_path_factory.mktemp("cul_de_sac_feedback"), "feedback", "--timeout", "240")


@pytest.fixture
def router() -> Iterator[str]:
    with router_process() as endpoint:
        yield endpoint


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
