"""``--cpu-latency-us``: a host asks the kernel to keep idle cores within N µs of waking.

The request goes to the real ``/dev/cpu_dma_latency`` and is read back from it:
in force while the host (or the request object) holds the file, gone when it
lets go; a host that cannot open the device — here, a mount namespace of the
test's own where the device is a read-only file, as in a container not given
it — stops with a message that says how to grant it; a bad value is a usage
error.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest

from deploy.processes import python_module
from lagr.hosting import cpu_latency
from tests.helpers.status import running_with_status

READ_ONLY_FILE = "/sys/devices/system/cpu/online"  # sysfs refuses writing even to root


DEVICE_USABLE = cpu_latency.permitted() and cpu_latency.current_us() is not None
needs_device = pytest.mark.skipif(not DEVICE_USABLE, reason=f"{cpu_latency.DEVICE} cannot be opened here")


def test_latency_values():
    assert cpu_latency.parse_latency_us("0") == 0
    assert cpu_latency.parse_latency_us("20") == 20
    for bad in ("-1", "2000000001", "fast", "1.5"):
        with pytest.raises(ValueError, match="microseconds"):
            cpu_latency.parse_latency_us(bad)


def test_a_missing_device_is_a_clear_error(tmp_path):
    with pytest.raises(cpu_latency.CpuLatencyError, match="does not exist"):
        cpu_latency.request(0, device=str(tmp_path / "cpu_dma_latency"))


def test_a_device_that_refuses_writing_is_a_clear_error():
    try:
        os.close(os.open(READ_ONLY_FILE, os.O_WRONLY))
        pytest.skip(f"{READ_ONLY_FILE} can be opened for writing here")
    except FileNotFoundError:
        pytest.skip(f"no {READ_ONLY_FILE} here")
    except PermissionError:
        pass
    with pytest.raises(cpu_latency.CpuLatencyError, match="not permitted.*udev"):
        cpu_latency.request(0, device=READ_ONLY_FILE)


@needs_device
def test_the_request_is_in_force_while_held_and_gone_after():
    before = cpu_latency.current_us()
    if before is not None and before <= 7:
        pytest.skip(f"something else on this machine already holds a latency of {before} µs")
    request = cpu_latency.request(7)
    try:
        assert request.held
        assert cpu_latency.current_us() == 7
    finally:
        request.release()
    assert not request.held
    assert cpu_latency.current_us() == before
    request.release()  # a second release does nothing


@pytest.mark.scenario
@pytest.mark.timeout(60)
@needs_device
def test_a_host_holds_the_request_while_it_runs(router, client):
    before = cpu_latency.current_us()
    if before is not None and before <= 3:
        pytest.skip(f"something else on this machine already holds a latency of {before} µs")
    with running_with_status(client(), router, "lowlevel", "lowlevel", "--cpu-latency-us", "3") as (host, status):
        assert status["cpu_latency_us"] == 3
        assert cpu_latency.current_us() == 3
        fds = Path(f"/proc/{host.proc.pid}/fd")
        assert any(os.readlink(fd) == cpu_latency.DEVICE for fd in fds.iterdir())
    assert cpu_latency.current_us() == before  # the kernel dropped it with the host's file


def _can_stand_in_for_the_device() -> bool:
    if os.geteuid() != 0 or shutil.which("unshare") is None:
        return False
    if not (Path(cpu_latency.DEVICE).exists() and Path(READ_ONLY_FILE).exists()):
        return False
    return subprocess.run(["unshare", "--mount", "true"], capture_output=True, timeout=30).returncode == 0


@pytest.mark.timeout(60)
@pytest.mark.skipif(not _can_stand_in_for_the_device(),
                    reason="needs root, a mount namespace and the device to stand a read-only file in its place")
@pytest.mark.scenario
def test_a_host_without_access_stops_with_a_clear_message():
    host = shlex.join(python_module("lowlevel", "--cpu-latency-us", "0", "--connect", "tcp/127.0.0.1:1"))
    script = f"mount --bind {READ_ONLY_FILE} {cpu_latency.DEVICE} && exec {host}"
    result = subprocess.run(["unshare", "--mount", "sh", "-c", script], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    assert "not permitted" in result.stderr and "udev" in result.stderr and "--cpu-latency-us" in result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.scenario
@pytest.mark.parametrize("value", ["-1", "soon"])
def test_a_bad_value_is_a_usage_error(value):
    result = subprocess.run(python_module("lowlevel", "--cpu-latency-us", value, "--connect", "tcp/127.0.0.1:1"),
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "--cpu-latency-us" in result.stderr and "microseconds" in result.stderr
