"""Every command and host answers --help; ``lagr bench`` writes its figures."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from deploy.cli import SUBCOMMANDS


def run(*argv, timeout=60):
    return subprocess.run(list(argv), capture_output=True, text=True, timeout=timeout)


@pytest.mark.scenario
@pytest.mark.parametrize("module", ["eye", "planner_host", "lowlevel", "sim_bridge", "deploy"])
def test_host_help(module):
    result = run(sys.executable, "-m", module, "--help")
    assert result.returncode == 0, result.stderr
    assert "usage:" in result.stdout


@pytest.mark.scenario
@pytest.mark.parametrize("command", sorted(SUBCOMMANDS))
def test_lagr_subcommand_help(command):
    result = run("lagr", command, "--help")
    assert result.returncode == 0, result.stderr
    assert "usage:" in result.stdout


@pytest.mark.scenario
def test_unknown_subcommand_is_a_clear_error():
    result = run("lagr", "fly")
    assert result.returncode == 2
    assert "invalid choice" in result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.scenario
def test_bench_prints_a_table_and_writes_json(tmp_path):
    out = tmp_path / "figures.json"
    result = run("lagr", "bench", "--only", "codec", "--quick", "--json", str(out), timeout=120)
    assert result.returncode == 0, result.stderr
    assert "codec.stereo_pair_encode_ms" in result.stdout
    figures = {f["name"]: f for f in json.loads(out.read_text())}
    assert set(figures) == {"codec.stereo_pair_encode_ms", "codec.stereo_pair_decode_ms", "machine.probe_ms",
                            "machine.steal_share"}
    assert figures["codec.stereo_pair_decode_ms"]["value"] > 0
    machine = figures["machine.probe_ms"]  # the machine's speed, before the suite and after it
    assert 0 < machine["value"] <= machine["peer_value"]
    assert "start" in machine["note"] and "after codec" in machine["note"]
    steal = figures["machine.steal_share"]  # what the hypervisor took meanwhile (/proc/stat)
    assert 0.0 <= steal["value"] <= 1.0 and steal["peer"] == "most, in codec"


@pytest.mark.scenario
def test_bench_rejects_unknown_names():
    result = run("lagr", "bench", "--only", "warp")
    assert result.returncode == 2
    assert "unknown benchmark" in result.stderr
