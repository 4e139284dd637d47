"""Simulator figures: rendering cost per camera image, physics speed, and the
simulator's share of a core at real time with cameras on."""

from __future__ import annotations

import statistics
import time

import numpy as np

from bench.figures import Figure
from deploy.processes import Child, cpu_seconds, python_module, router_process
from lagr.hosting.thread_pools import OPENCV_SPINNING
from sim_bridge.cameras import CameraRig
from sim_bridge.render import Scene
from sim_bridge.vehicle import Vehicle
from sim_bridge.world import load_world


def _render_ms(world_name: str, repeat: int) -> float:
    world = load_world(world_name)
    scene, rig, rng = Scene(world, 0), CameraRig(), np.random.default_rng(0)
    x0, y0, yaw0 = world.start
    samples = []
    for i in range(repeat):
        pose = (x0 + 0.1 * (i % 30), y0, yaw0 + 0.2 * i)
        start = time.perf_counter()
        rig.render_pair(scene, pose, "left" if i % 2 else "right", rng)
        samples.append((time.perf_counter() - start) * 1e3 / 2)
    return statistics.median(samples)


def _physics_rtf(seconds: float) -> float:
    vehicle = Vehicle(load_world("cul_de_sac"))
    dt = 1 / 200
    steps = int(seconds / dt)
    start = time.perf_counter()
    for i in range(steps):
        vehicle.set_wheel_targets(0.5 + 0.3 * ((i // 400) % 2), 0.6)
        vehicle.step(dt)
    return seconds / (time.perf_counter() - start)


def _cpu_share_rtf1(wall_s: float, env: dict[str, str] | None = None) -> float:
    with router_process() as endpoint:
        child = Child(python_module("sim_bridge", "--connect", endpoint, "--world", "cul_de_sac"), name="sim",
                      env=env)
        try:
            child.wait_for_line("started", 30)
            time.sleep(1.0)  # let start-up (imports, scene set-up) pass before measuring
            cpu0, t0 = cpu_seconds(child.proc.pid), time.monotonic()
            time.sleep(wall_s)
            cpu1, t1 = cpu_seconds(child.proc.pid), time.monotonic()
        finally:
            child.stop()
    return (cpu1 - cpu0) / (t1 - t0)


def run(quick: bool = False) -> list[Figure]:
    repeat = 20 if quick else 120
    cul = _render_ms("cul_de_sac", repeat)
    forest = _render_ms("forest", repeat)
    open_field = _render_ms("open_field", repeat)
    physics = _physics_rtf(10.0 if quick else 60.0)
    settled, spinning = [], []
    share_s = 3.0 if quick else 10.0
    for _ in range(1 if quick else 3):  # alternate, so a noisy spell hits both
        settled.append(_cpu_share_rtf1(share_s))
        spinning.append(_cpu_share_rtf1(share_s, env=OPENCV_SPINNING))
    share = statistics.median(settled)
    return [
        Figure("sim.render_ms", cul, "ms", "<= 8", note=f"320x240, median of {repeat} on cul_de_sac; "
               f"forest {forest:.1f} ms, open_field {open_field:.1f} ms"),
        Figure("sim.render_ms_forest", forest, "ms", "<= 8"),
        Figure("sim.camera_share", 4 * 4 * cul / 1000.0, "cores", "<= 0.15",
               note="four cameras at 4 Hz at the cul_de_sac render cost"),
        Figure("sim.physics_rtf", physics, "x", ">= 50", note="vehicle + contacts at 200 Hz, no cameras, no I/O"),
        Figure("sim.cpu_share_rtf1", share, "cores", peer="OpenCV pool spinning",
               peer_value=statistics.median(spinning),
               note="cul_de_sac at RTF 1: physics, CAN, 4 cameras at 4 Hz, truth and clock publishing; median of "
                    "alternating runs; peer: OpenCV's pool threads spinning between jobs (its default)"),
    ]
