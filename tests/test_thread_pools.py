"""Hosts keep OpenCV's and OpenBLAS's pool threads from spinning while they wait for work.

On a machine the whole robot shares, a pool thread that spins takes a core from a
host with work to do (lagr/hosting/thread_pools.py). Each host's entry point settles the
pools before numpy and OpenCV load. What the settled pool saves is a benchmark
figure, not a test: ``lagr bench --only sim`` (``sim.cpu_share_rtf1`` against
the OpenCV pool spinning).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from lagr.hosting.thread_pools import POOL_ENVIRONMENT

ENTRY_ENV = """
import json, os, runpy, sys
sys.argv = [sys.argv[1], "--help"]
try:
    runpy.run_module(sys.argv[0], run_name="__main__")
except SystemExit:
    pass
from lagr.hosting.thread_pools import POOL_ENVIRONMENT
print(json.dumps({name: os.environ.get(name) for name in POOL_ENVIRONMENT}))
"""


def _clean_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in POOL_ENVIRONMENT}


@pytest.mark.scenario
@pytest.mark.timeout(120)
@pytest.mark.parametrize("host", ["sim_bridge", "eye", "planner_host", "lowlevel"])
def test_every_host_entry_point_settles_the_pools(host):
    result = subprocess.run([sys.executable, "-c", ENTRY_ENV, host], capture_output=True, text=True, timeout=60,
                            env=_clean_env())
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.strip().splitlines()[-1]) == POOL_ENVIRONMENT
