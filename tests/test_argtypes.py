"""Every command's numbers are read by one bounded type (``lagr.hosting.argtypes``) and refused in one line."""

import argparse

import pytest

from lagr.hosting.argtypes import bounded, float_tuple, image_size, non_negative, port, positive, positive_int


@pytest.mark.parametrize("parse, text, value", [
    (positive, "0.5", 0.5),
    (non_negative, "0", 0.0),
    (positive_int, "3", 3),
    (port, "7447", 7447),
    (bounded(-1, 1), "-1", -1.0),
])
def test_a_number_in_range_is_read(parse, text, value):
    assert parse(text) == value


@pytest.mark.parametrize("parse, text, message", [
    (positive, "0", "expected a positive number, got '0'"),
    (positive, "nan", "expected a finite number, got 'nan'"),
    (positive, "inf", "expected a finite number"),
    (positive, "fast", "expected a number, got 'fast'"),
    (non_negative, "-0.1", "expected zero or a positive number"),
    (positive_int, "0", "expected a whole number of at least 1, got '0'"),
    (positive_int, "2.5", "expected a whole number, got '2.5'"),
    (port, "70000", "expected a whole number from 0 to 65535"),
    (bounded(0, 1, above=True), "0", "expected a number from 0 to 1"),
    (bounded(high=5), "6", "expected a number of at most 5"),
    (float_tuple(2, "--datum"), "1,nan", "--datum must be 2 comma-separated numbers"),
    (float_tuple(2, "--datum"), "1,2,3", "--datum must be 2 comma-separated numbers"),
    (image_size((64, 48), (640, 480)), "320", "image size must be WxH"),
    (image_size((64, 48), (640, 480)), "1280x960", "image size 1280x960 is outside 64x48 .. 640x480"),
])
def test_a_bad_number_is_refused_in_one_line(parse, text, message):
    with pytest.raises(argparse.ArgumentTypeError) as refused:
        parse(text)
    assert message in str(refused.value) and "\n" not in str(refused.value)


def test_no_command_reads_a_bare_float_or_int():
    """A bare ``type=float`` would take nan and inf; every command goes through lagr.hosting.argtypes."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    bare = [f"{path.relative_to(root)}:{n}" for package in ("bag", "deploy", "experiments", "eye", "lagr",
                                                            "lowlevel", "planner_host", "sim_bridge", "bench")
            for path in (root / package).rglob("*.py")
            for n, line in enumerate(path.read_text().splitlines(), 1)
            if re.search(r"(?<![\w.])type=(float|int)\b", line) and path.name != "argtypes.py"]
    assert bare == []
