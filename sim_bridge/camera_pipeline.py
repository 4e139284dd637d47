"""The simulator's cameras as a pipeline: render in a child process, publish at a fixed sim delay.

Rendering a stereo pair takes longer than a 10 ms tick, and in lock-step every
host waits while the simulator works. So a pair captured at sim time t (the
robot's pose then) is rendered and encoded while the simulator ticks on, and
is handed back for publishing at the first tick at or after t +
``latency_s`` — stamped t, as a camera's frame arrives a little after its
exposure. The delay is in sim time, so it is the same however loaded the
machine is; if the renderer is not done by then, the simulator waits for it.
With a latency of 0 a pair is published in the tick that captured it.

The renderer is a child process of its own, not a thread. On a thread it
shared the simulator's GIL with the tick loop: each Zenoh put and each
lock-step answer of the loop gives the GIL up and waits to get it back, and
the render thread, niced so the tick loop runs first, held it while the OS
ran other hosts. One process renders every pair, in capture order, from one
noise stream, so runs still repeat; it runs niced, dies with the simulator,
and hands back each pair as its three encoded messages.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
from collections import deque
from concurrent.futures import Future, ProcessPoolExecutor

import numpy as np

from lagr import images, messages
from sim_bridge.cameras import CameraRig, RigParams
from sim_bridge.render import Scene
from sim_bridge.world import World

# Ticks are 10 ms apart; a capture is due at the tick whose time reaches its
# publish time, give or take float rounding.
_EPS_S = 1e-9
RENDER_NICE = 10  # the renderer has until the publish tick; the tick loop has no slack
_PR_SET_PDEATHSIG = 1

_renderer: dict = {}  # in the child: its scene, rig and noise stream


def _start_renderer(world: World, seed: int, width: int, height: int) -> None:
    """The child's set-up: die with the simulator, yield to it, build the scene once."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass  # not Linux: the child still ends when the simulator closes the pipeline
    try:
        os.nice(RENDER_NICE)
    except OSError:
        pass
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is for the simulator, which closes us
    _renderer.update(scene=Scene(world, seed), rig=CameraRig(RigParams(width=width, height=height)),
                     rng=np.random.default_rng([seed, 1]))


def _render_pair(t: float, pair: str, pose: tuple[float, float, float]) -> list[bytes]:
    """One pair seen from ``pose`` at ``t``, as encoded stereo, depth and label messages (in the child)."""
    scene, rig, rng = _renderer["scene"], _renderer["rig"], _renderer["rng"]
    left, right = rig.render_pair(scene, pose, pair, rng)
    frame = f"{pair}_left_optical"
    return [messages.encode(msg) for msg in (
        images.stereo_pair_msg(t, pair, left.rgb, right.rgb, rig.intrinsics.fx, rig.params.baseline_m,
                               rig.left_in_base(pair)),
        images.image_msg(left.depth, t, frame, "32FC1"),
        images.image_msg(left.label, t, frame, "mono8"),
    )]


class CameraPipeline:
    def __init__(self, latency_s: float, world: World, seed: int, width: int, height: int) -> None:
        self.latency_s = latency_s
        # spawn, not fork: the simulator's Zenoh session runs threads a forked child would not have
        self._worker = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                                           initializer=_start_renderer, initargs=(world, seed, width, height))
        self._in_flight: deque[tuple[float, str, Future[list[bytes]]]] = deque()

    def capture(self, t: float, pair: str, pose: tuple[float, float, float]) -> None:
        """Start rendering ``pair`` as seen from ``pose`` at ``t``."""
        self._in_flight.append((t + self.latency_s, pair, self._worker.submit(_render_pair, t, pair, pose)))

    def due(self, t: float) -> list[tuple[str, list[bytes]]]:
        """The pairs to publish at tick ``t``, in capture order (waits for unfinished ones)."""
        ready = []
        while self._in_flight and self._in_flight[0][0] <= t + _EPS_S:
            _, pair, future = self._in_flight.popleft()
            ready.append((pair, future.result()))
        return ready

    def close(self) -> None:
        self._worker.shutdown(wait=True, cancel_futures=True)
