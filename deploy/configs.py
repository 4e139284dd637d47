"""Where the shipped per-host Zenoh configs live (``deploy/zenoh/*.json5``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

HOST_CONFIGS = {
    "router": "router.json5",
    "sim": "sim.json5",
    "lowlevel": "lowlevel.json5",
    "eye/left": "eye.json5",
    "eye/right": "eye.json5",
    "planner": "planner.json5",
    "tools": "tools.json5",
}


def config_dir() -> Path:
    return Path(str(resources.files("deploy") / "zenoh"))


def config_for(host: str) -> Path:
    return config_dir() / HOST_CONFIGS[host]
