"""Plausibility checks: what decodes but must not reach a handler."""

from __future__ import annotations

import math

import numpy as np
import pytest

from experiments.fuzz import KINDS, garbage, targets
from lagr.wire import images, messages, validate
from lagr.wire.keys import Keys


def test_real_messages_pass():
    odom = messages.default("nav_msgs/msg/Odometry", header=messages.header(12.0, "map"))
    pair = images.stereo_pair_msg(12.0, "left", np.zeros((48, 64, 3), np.uint8), np.zeros((48, 64, 3), np.uint8),
                                  50.0, 0.12, np.eye(4))
    for msg in (odom, pair, messages.default("geometry_msgs/msg/PoseStamped")):
        assert validate.problem(msg, now=12.5) is None


@pytest.mark.parametrize("mutate, word", [
    (lambda m: setattr(m.twist.linear, "x", math.nan), "nan"),
    (lambda m: setattr(m.twist.angular, "z", -math.inf), "inf"),
    (lambda m: setattr(m.header.stamp, "sec", 2**31 - 1), "from the clock"),
    (lambda m: setattr(m.header.stamp, "sec", -5), "negative"),
])
def test_poisoned_commands_are_named(mutate, word):
    cmd = messages.default("geometry_msgs/msg/TwistStamped", header=messages.header(30.0))
    mutate(cmd)
    assert word in validate.problem(cmd, now=30.0)


def test_images_whose_data_does_not_match_their_size_are_named():
    pair = images.stereo_pair_msg(1.0, "left", np.zeros((48, 64, 3), np.uint8), np.zeros((48, 64, 3), np.uint8),
                                  50.0, 0.12, np.eye(4))
    pair.left.height = 4096
    assert "says 64x4096" in validate.problem(pair, now=1.0) or "bytes" in validate.problem(pair, now=1.0)


def test_every_fuzz_message_that_decodes_is_caught_or_harmless():
    """Whatever of the fuzzer's output decodes as the key's type is either rejected here,
    or is a default message (all zeros) that hosts already treat as meaningless."""
    rng = np.random.default_rng(3)
    for typename in set(targets(Keys()).values()):
        for kind in ("nonfinite", "huge", "stamp"):
            for _ in range(5):
                try:
                    msg = messages.decode(garbage(typename, kind, rng), typename)
                except messages.DecodeError:
                    continue
                if kind == "stamp" and not hasattr(msg, "header"):
                    continue
                reason = validate.problem(msg, now=100.0)
                # what the fuzzer could not poison (no float field, no variable array) is a default message,
                # or arrays large but within bounds, which handlers take (bounded cost)
                default = messages.encode(msg) == messages.encode(messages.default(typename))
                bounded = kind == "huge" and all(
                    not isinstance(v, np.ndarray) or v.size <= validate.MAX_ARRAY for _, v in validate._fields(msg))
                assert reason is not None or default or bounded, (typename, kind)
    assert KINDS


def test_a_stamp_hours_from_a_simulated_clock_that_has_not_started_is_refused_too():
    """Before its first tick a simulated clock reads 0: a goal stamped 2**31 - 1 s (the fuzzer's) is as
    implausible then as later, and a host that took it would drive to a garbage goal."""
    goal = messages.default("geometry_msgs/msg/PoseStamped", header=messages.header(0.0, "map"))
    goal.header.stamp.sec = 2**31 - 1
    assert "from the clock" in validate.problem(goal, now=0.0)
    goal.header.stamp.sec = 3
    assert validate.problem(goal, now=0.0) is None, "a stamp near the start of sim time is fine"
