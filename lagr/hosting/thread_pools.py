"""The native thread pools of numpy and OpenCV, told how to behave before either is imported.

Every host is a process of its own with its own rate loops, and in lock-step the
robot's hosts share the machine's cores: a pool thread that spins while it waits
for work takes a core from a host that has some. OpenBLAS workers spin when
idle, so each host keeps one BLAS thread. OpenCV keeps its pool (the stereo
matcher runs in parallel on an eye computer with cores to spare), but its
threads sleep when they run out of work instead of spinning on ``sched_yield``
for 2000 (worker) and 10000 (caller) rounds first: the simulator's renderer
spent 0.13 of its 0.60 cores so (``python3 -c "from bench.sim import
_cpu_share_rtf1; print(_cpu_share_rtf1(10.0))"``: 0.60 → 0.47).

Each host's ``__main__`` calls :func:`settle_thread_pools` first; a value
already in the environment wins.
"""

from __future__ import annotations

import os

POOL_ENVIRONMENT = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "OPENCV_THREAD_POOL_ACTIVE_WAIT_WORKER": "0",
    "OPENCV_THREAD_POOL_ACTIVE_WAIT_MAIN": "0",
}
# OpenCV's own default, for measuring against: its pool spins this many rounds before it sleeps
OPENCV_SPINNING = {"OPENCV_THREAD_POOL_ACTIVE_WAIT_WORKER": "2000", "OPENCV_THREAD_POOL_ACTIVE_WAIT_MAIN": "10000"}


def settle_thread_pools() -> None:
    """Set :data:`POOL_ENVIRONMENT` where the environment does not say otherwise (before numpy or cv2 loads)."""
    for name, value in POOL_ENVIRONMENT.items():
        os.environ.setdefault(name, value)
