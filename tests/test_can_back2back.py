"""python-can's own back-to-back suite, run against the ``zenoh`` interface: it behaves like any python-can bus.

The suite is python-can's ``test/back2back_test.py`` (and the ``test/config.py`` it imports) at the
installed version, from that version's source distribution on PyPI (LGPL-3.0, like python-can; it is
fetched, not kept here) into a cache outside the checkout (``$LAGR_CACHE`` or ``~/.cache/lagr``). Its
two test classes for any bus, ``Back2BackTestCase`` and ``TestThreadSafeBus``, are pointed at our
interface on a router of this test's own, each test on a channel of its own. Every case must pass or be
skipped for a reason python-can itself gives.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import tarfile
import unittest
import uuid
from pathlib import Path

import can
import pytest

SUITE_FILES = ("test/back2back_test.py", "test/config.py")
PYTHON_CAN_S_OWN_SKIPS = ("TODO: how shall this be treated",
                          "the timing sensitive behaviour cannot be reproduced reliably on a CI server")


def _suite_package() -> str:
    """The suite's files as an importable package of the cache; its name."""
    version = can.__version__
    cache = Path(os.environ.get("LAGR_CACHE", Path.home() / ".cache" / "lagr")) / f"python-can-{version}"
    package = f"pcan_back2back_{version.replace('.', '_')}"
    target = cache / package
    if not all((target / Path(name).name).exists() for name in SUITE_FILES):
        cache.mkdir(parents=True, exist_ok=True)
        subprocess.run([sys.executable, "-m", "pip", "download", f"python-can=={version}", "--no-binary", ":all:",
                        "--no-deps", "--quiet", "-d", str(cache)], check=True, timeout=300)
        sdist = next(cache.glob("python_can-*.tar.gz"))
        target.mkdir(exist_ok=True)
        with tarfile.open(sdist) as archive:
            for name in SUITE_FILES:
                member = archive.extractfile(f"{sdist.name.removesuffix('.tar.gz')}/{name}")
                (target / Path(name).name).write_bytes(member.read())
        (target / "__init__.py").write_text("")
    if str(cache) not in sys.path:
        sys.path.insert(0, str(cache))
    return package


def _on_zenoh(case: type[unittest.TestCase]) -> type[unittest.TestCase]:
    class OnZenoh(case):
        INTERFACE_1 = INTERFACE_2 = "zenoh"

        def setUp(self) -> None:
            self.CHANNEL_1 = self.CHANNEL_2 = f"b2b-{uuid.uuid4().hex[:12]}"
            super().setUp()

    OnZenoh.__name__ = OnZenoh.__qualname__ = f"{case.__name__}OnZenoh"
    return OnZenoh


@pytest.mark.scenario
@pytest.mark.timeout(300)
def test_python_can_s_back_to_back_suite_passes_on_the_zenoh_interface(router, monkeypatch):
    suite_module = importlib.import_module(f"{_suite_package()}.back2back_test")
    monkeypatch.setenv("LAGR_ZENOH_CONNECT", router)  # where every can.Bus(interface="zenoh") of the suite goes
    suite = unittest.TestSuite()
    for case in (suite_module.Back2BackTestCase, suite_module.TestThreadSafeBus):
        suite.addTests(unittest.defaultTestLoader.loadTestsFromTestCase(_on_zenoh(case)))
    result = unittest.TextTestRunner(stream=open(os.devnull, "w"), verbosity=0).run(suite)  # noqa: SIM115
    problems = [f"{test.id()}: {trace.strip().splitlines()[-1]}" for test, trace in result.failures + result.errors]
    assert not problems, "\n".join(problems)
    # only what python-can skips itself: its own TODOs for every interface, and its timing test when the
    # environment says CI (its config reads ``CI``, ``GITHUB_ACTIONS``, ...), nothing of ours
    reasons = {why for _, why in result.skipped}
    assert all(why.startswith(PYTHON_CAN_S_OWN_SKIPS) for why in reasons), reasons
    assert result.testsRun >= 30
