"""One experiment run = one full ``lagr up`` mission in its own directory.

A run directory holds ``summary.json``, ``figure.png``, ``map.npz``,
``run.mcap`` (every message but the camera images, which would make a
cul-de-sac run 150 MB) and ``launcher.log``. A run whose directory already
has a valid summary is not run again, so an interrupted experiment resumes
where it stopped.
"""

from __future__ import annotations

import json
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from lagr.vehicle.vehicle_profile import DEFAULT_VEHICLE
from lagr.wire.keys import Keys


@dataclass(frozen=True)
class RunSpec:
    world: str  # shipped name or path
    world_name: str
    mode: str
    seed: int
    out: Path
    timeout_s: float = 240.0
    stuck_after_s: float = 90.0
    vehicle: str = DEFAULT_VEHICLE  # what lagr up --vehicle takes

    @property
    def summary_path(self) -> Path:
        return self.out / "summary.json"

    @property
    def recording(self) -> Path:
        return self.out / "run.mcap"


def finished(spec: RunSpec) -> dict | None:
    """The run's summary if it already finished, else None."""
    try:
        summary = json.loads(spec.summary_path.read_text())
    except (OSError, ValueError):
        return None
    return summary if summary.get("outcome") in ("goal", "collision", "stuck", "timeout") else None


def run_one(spec: RunSpec, ns: str | None = None) -> dict:
    """Run the mission (unless finished already) and return its summary; ``ns``: its key namespace (runs side
    by side each have one, beside a router port of their own)."""
    done = finished(spec)
    if done is not None:
        done["resumed"] = True
        return done
    spec.out.mkdir(parents=True, exist_ok=True)
    keys = Keys.resolve(ns)
    excludes = [keys.camera_all(), *keys.truth_images()]
    argv = ["lagr", "up", "--world", spec.world, "--mode", spec.mode, "--seed", str(spec.seed),
            "--out", str(spec.out), "--router", "auto", "--quiet", "--timeout", f"{spec.timeout_s:g}",
            "--stuck-after", f"{spec.stuck_after_s:g}", "--record", str(spec.recording), "--vehicle", spec.vehicle,
            *[a for e in excludes for a in ("--record-exclude", e)], *(["--ns", ns] if ns else [])]
    t0 = time.monotonic()
    with open(spec.out / "launcher.log", "w") as log:
        result = subprocess.run(argv, stdout=log, stderr=subprocess.STDOUT, text=True,
                                timeout=spec.timeout_s * 4 + 300)
    summary = finished(spec)
    if summary is None:
        raise RuntimeError(f"{spec.out}: lagr up exited {result.returncode} without a summary "
                           f"(see {spec.out / 'launcher.log'})")
    summary["run_wall_s"] = round(time.monotonic() - t0, 1)
    return summary
