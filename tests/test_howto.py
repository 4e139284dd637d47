"""docs/howto.md's Python blocks run as written: its controller, map layer and host are real ones."""

import re
from pathlib import Path

import numpy as np

from lagr.hosting.host import Host
from lagr.wire import messages, status
from planner_host.arbiter import Arbiter
from planner_host.controllers import Controller

HOWTO = Path(__file__).resolve().parent.parent / "docs" / "howto.md"


def _run_blocks() -> dict:
    namespace: dict = {}
    for block in re.findall(r"```python\n(.*?)```", HOWTO.read_text(), re.DOTALL):
        exec(compile(block, str(HOWTO), "exec"), namespace)  # each block's asserts hold
    return namespace


def test_the_howto_blocks_run_and_make_what_they_say():
    ns = _run_blocks()
    keep_heading = ns["KeepHeading"]()
    assert isinstance(keep_heading, Controller)
    assert isinstance(Arbiter([keep_heading]).decide(ns["ctx"]).vetoed, np.ndarray)
    assert "keep_out" in ns["mapper"].grids(), "the new layer's grid is part of the saved map"
    assert issubclass(ns["Thermometer"], Host)
    own = ns["Thermometer"].status_fields
    assert status.encode_fields("thermometer", {"readings": 3}, own) == [("readings", "3")]
    parser = ns["Thermometer"].build_parser()
    assert parser.parse_args(["--rate", "2"]).rate == 2.0
    assert messages.encode(messages.default("std_msgs/msg/Float32", data=ns["read_celsius"]()))
