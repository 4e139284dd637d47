"""Keys come from one namespace, and no module but lagr/wire/keys.py spells one."""

from __future__ import annotations

import pathlib
import re

import pytest

from lagr.wire.keys import KeyExprError, Keys, resolve_namespace

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ["lagr", "eye", "planner_host", "lowlevel", "sim_bridge", "deploy", "bench", "experiments", "bag"]
# A string literal that starts like one of our keys: "lagr/...", "{ns}/...", "{self.ns}/..."
KEY_LITERAL = re.compile(r"""["'](lagr/|\{(self\.)?(ns|namespace|prefix)\}/)""")


def test_default_namespace(monkeypatch):
    monkeypatch.delenv("LAGR_NS", raising=False)
    keys = Keys.resolve()
    assert keys.odom() == "lagr/lowlevel/odom"
    assert keys.stereo("left") == "lagr/sim/camera/left/stereo"
    assert keys.terrain("right") == "lagr/eye/right/terrain"
    assert keys.map_update() == "lagr/planner/map/update"
    assert keys.can("vehicle") == "lagr/can/vehicle"
    assert keys.status("eye/left") == "lagr/eye/left/status"


def test_namespace_from_environment_and_argument(monkeypatch):
    monkeypatch.setenv("LAGR_NS", "robot2")
    assert Keys.resolve().clock() == "robot2/clock"
    assert Keys.resolve("fleet/r7").cmd() == "fleet/r7/planner/cmd"


@pytest.mark.parametrize("bad", ["a*b", "x/**", "sp ace", "$", "a//b"])
def test_bad_namespace_is_rejected(bad):
    with pytest.raises(KeyExprError):
        resolve_namespace(bad)


def test_bad_pair_is_rejected():
    with pytest.raises(KeyExprError):
        Keys().stereo("le*ft")


def test_no_key_literal_outside_keys_module():
    offenders = []
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            if path == ROOT / "lagr" / "wire" / "keys.py":
                continue
            for number, line in enumerate(path.read_text().splitlines(), 1):
                if KEY_LITERAL.search(line):
                    offenders.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not offenders, "key literals outside lagr/wire/keys.py:\n" + "\n".join(offenders)


def test_no_host_but_the_simulator_touches_truth_keys():
    offenders = []
    for package in ["eye", "planner_host", "lowlevel"]:
        for path in (ROOT / package).rglob("*.py"):
            text = path.read_text()
            if ".truth(" in text or ".truth_all(" in text or "SimTruth" in text:
                offenders.append(str(path.relative_to(ROOT)))
    assert not offenders, f"truth is for evaluation only: {offenders}"
