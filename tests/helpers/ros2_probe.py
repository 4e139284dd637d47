"""The hiroz ROS 2 client the ROS 2 tests look through (``tests/ros2_client``), built once into a cache."""

from __future__ import annotations

import shutil
import subprocess
from functools import cache
from pathlib import Path

BUILD_SCRIPT = Path(__file__).resolve().parent.parent / "ros2_client" / "build.sh"
BUILD_TIMEOUT_S = 2400  # a cold build compiles Zenoh and hiroz: about 14 minutes on 2 cores


@cache
def probe_binary() -> Path | None:
    """The client's path, built if it is not yet (seconds when cached); None where there is no cargo."""
    if shutil.which("cargo") is None:
        return None
    built = subprocess.run([str(BUILD_SCRIPT)], capture_output=True, text=True, timeout=BUILD_TIMEOUT_S)
    if built.returncode != 0:
        raise RuntimeError(f"building the hiroz client failed:\n{built.stderr[-3000:]}")
    return Path(built.stdout.strip().splitlines()[-1])


def probe(router: str, *args: str, timeout: float = 60.0, domain: int = 0) -> subprocess.CompletedProcess:
    binary = probe_binary()
    assert binary is not None
    return subprocess.run([str(binary), "--connect", router, "--domain", str(domain), *args], capture_output=True,
                          text=True, timeout=timeout)


def start_probe(router: str, *args: str, domain: int = 0) -> subprocess.Popen:
    binary = probe_binary()
    assert binary is not None
    return subprocess.Popen([str(binary), "--connect", router, "--domain", str(domain), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
