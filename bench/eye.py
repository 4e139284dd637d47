"""Eye figures: one stereo pair through stereo, traversability and projection
(320×240 and 640×480) on one core, and the eye's peak memory.

Measured in a child process that pins OpenCV and BLAS to one thread, as an
eye computer with a core to itself would run.
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import tempfile
import time

from bench.figures import Figure
from deploy.processes import Child, python_module


def _rigs() -> dict:
    """The rigs measured, by figure: the simulator's; a 640x480 12 cm rig on the same mount; a car rig."""
    from sim_bridge.cameras import CAR_RIG, RigParams

    return {"eye.pair_ms": RigParams(), "eye.pair_ms_640": RigParams(width=640, height=480),
            "eye.pair_ms_1242": CAR_RIG}


def _render(rig_name: str, path: str) -> None:
    import numpy as np

    from sim_bridge.cameras import CameraRig
    from sim_bridge.render import Scene
    from sim_bridge.world import load_world

    scene, rig = Scene(load_world("cul_de_sac"), 0), CameraRig(_rigs()[rig_name])
    pairs = [rig.render_pair(scene, (0.2 * i, 0.05 * i, 0.1 * i), "left") for i in range(8)]
    k = rig.intrinsics
    pose = rig.left_in_base("left")
    np.savez(path, left=np.stack([p[0].rgb for p in pairs]), right=np.stack([p[1].rgb for p in pairs]),
             intrinsics=np.array([k.width, k.height, k.fx, k.cx, k.cy, rig.params.baseline_m]),
             mount=np.array([pose.position.x, pose.position.y, pose.position.z, pose.orientation.x,
                             pose.orientation.y, pose.orientation.z, pose.orientation.w]))


def _process(path: str, repeat: int) -> dict:
    """What an eye computer runs, and nothing else: its peak memory is the eye's."""
    import cv2
    import numpy as np

    from eye.geometry import quaternion_matrix
    from eye.processor import Calibration, EyeProcessor

    cv2.setNumThreads(1)
    data = np.load(path)
    w, h, fx, cx, cy, baseline = data["intrinsics"]
    mount = np.eye(4)
    mount[:3, :3] = quaternion_matrix(*data["mount"][3:])
    mount[:3, 3] = data["mount"][:3]
    cal = Calibration(int(w), int(h), fx, cx, cy, baseline, mount)
    processor = EyeProcessor()
    hazards = np.array([[3.0, 0.5], [4.0, -0.5]])
    lefts, rights = data["left"], data["right"]  # out of the file once: reading it is not the eye's work
    samples, sgbm = [], []
    for i in range(repeat):
        j = i % len(lefts)
        start = time.perf_counter()
        processor.process(lefts[j], rights[j], cal, (0.2 * j, 0.05 * j, 0.1 * j), hazards)
        samples.append((time.perf_counter() - start) * 1e3)
        start = time.perf_counter()  # the floor of the eye's work: the matcher alone on the same pair
        work = processor.rig.work_size  # the matcher works at the rig's working resolution
        left, right = (cv2.resize(image, work, interpolation=cv2.INTER_AREA) if processor.rig.scale != 1.0
                       else image for image in (lefts[j], rights[j]))
        processor.tuned.matcher.disparity(left, right)
        sgbm.append((time.perf_counter() - start) * 1e3)
    with open("/proc/self/status") as fh:
        peak_kb = next(int(line.split()[1]) for line in fh if line.startswith("VmHWM"))
    return {"ms": statistics.median(samples[2:]), "sgbm_ms": statistics.median(sgbm[2:]), "rss_mb": peak_kb / 1024,
            "work_width": processor.rig.work_size[0], "disparities": processor.rig.num_disparities}


def _measure(rig_name: str, repeat: int) -> dict:
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "pairs.npz")
        render = Child(python_module("bench.eye", "--render", rig_name, path), name="bench-render")
        if render.proc.wait(timeout=300) != 0:
            raise RuntimeError(render.text())
        render.stop()
        child = Child(python_module("bench.eye", "--process", path, str(repeat)),
                      env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}, name="bench-eye")
        try:
            line = child.wait_for_line("{", 300)
        finally:
            child.stop()
    return json.loads(line)


def run(quick: bool = False) -> list[Figure]:
    rigs = _rigs()
    measured = {name: _measure(name, (15 if quick else 60) if name == "eye.pair_ms" else (6 if quick else 20))
                for name in rigs}
    figures = []
    for name, m in measured.items():
        r = rigs[name]
        width, height, baseline, mount_z = r.width, r.height, r.baseline_m, r.mount_z
        # Their target is a ratio to an earlier revision (docs/performance.md, lagr bench --base), not a
        # time; the 4 Hz budget, 250 ms a pair, is the car rig's.
        figures.append(Figure(name, m["ms"], "ms", "<= 250" if width > 640 else "", peer="SGBM alone",
                              peer_value=m["sgbm_ms"],
                              note=f"{width}x{height}, {baseline:g} m baseline, {mount_z:g} m up: worked at "
                                   f"{m['work_width']} px wide with {m['disparities']} disparities; stereo + "
                                   "traversability + projection, one thread; the peer is the matcher alone"))
    figures.append(Figure("eye.rss_mb", max(m["rss_mb"] for m in measured.values()), "MB", "<= 300",
                          note="peak resident memory of a process running only the eye's processing"))
    return figures


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--render" and sys.argv[2] in _rigs():
        _render(sys.argv[2], sys.argv[3])
    elif len(sys.argv) == 4 and sys.argv[1] == "--process":
        print(json.dumps(_process(sys.argv[2], int(sys.argv[3]))), flush=True)
    else:
        sys.exit(f"usage: python -m bench.eye --render {{{'|'.join(_rigs())}}} FILE | --process FILE REPEAT "
                 "(run by lagr bench)")
