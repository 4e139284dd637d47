"""Hosts keep OpenCV's and OpenBLAS's pool threads from spinning while they wait for work.

On a machine the whole robot shares, a pool thread that spins takes a core from a
host with work to do (lagr/thread_pools.py). Each host's entry point settles the
pools before numpy and OpenCV load, and the settled pool costs less CPU for the
same work than OpenCV's default.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys

import pytest

from lagr.thread_pools import OPENCV_SPINNING, POOL_ENVIRONMENT

# 200 parallel blurs with idle gaps between them, as a renderer works: the CPU of the pool's threads
POOL_CPU = """
import os, time
from lagr.thread_pools import settle_thread_pools
settle_thread_pools()
import cv2, numpy as np
image = np.random.default_rng(0).integers(0, 255, (240, 320, 3), dtype=np.uint8)
def pool_cpu():
    total = 0
    for tid in os.listdir("/proc/self/task"):
        if tid != str(os.getpid()):
            fields = open(f"/proc/self/task/{tid}/stat").read().rsplit(")", 1)[1].split()
            total += int(fields[11]) + int(fields[12])
    return total / os.sysconf("SC_CLK_TCK")
before = pool_cpu()
for _ in range(200):
    cv2.GaussianBlur(image, (0, 0), 2.0)
    time.sleep(0.005)
print(pool_cpu() - before)
"""

ENTRY_ENV = """
import json, os, runpy, sys
sys.argv = [sys.argv[1], "--help"]
try:
    runpy.run_module(sys.argv[0], run_name="__main__")
except SystemExit:
    pass
from lagr.thread_pools import POOL_ENVIRONMENT
print(json.dumps({name: os.environ.get(name) for name in POOL_ENVIRONMENT}))
"""


def _pool_cpu(env: dict[str, str]) -> float:
    result = subprocess.run([sys.executable, "-c", POOL_CPU], capture_output=True, text=True, timeout=60,
                            env={**_clean_env(), **env})
    assert result.returncode == 0, result.stderr
    return float(result.stdout.strip().splitlines()[-1])


def _clean_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in POOL_ENVIRONMENT}


@pytest.mark.timeout(120)
def test_a_settled_opencv_pool_does_not_spin_between_jobs():
    settled, default = [], []
    for _ in range(3):  # alternate, so a busy moment of the machine falls on both
        settled.append(_pool_cpu({}))
        default.append(_pool_cpu(OPENCV_SPINNING))
    # here: 0.10 s against 0.27-0.29 s of pool CPU for the same 200 blurs
    assert statistics.median(settled) < 0.7 * statistics.median(default), (settled, default)


@pytest.mark.timeout(120)
@pytest.mark.parametrize("host", ["sim_bridge", "eye", "planner_host", "lowlevel"])
def test_every_host_entry_point_settles_the_pools(host):
    result = subprocess.run([sys.executable, "-c", ENTRY_ENV, host], capture_output=True, text=True, timeout=60,
                            env=_clean_env())
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.strip().splitlines()[-1]) == POOL_ENVIRONMENT
