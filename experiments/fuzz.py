"""A fuzz publisher: garbage on every key a host subscribes to, at a high rate.

Kinds of garbage, in turn, on each key:

* ``random``     random bytes under the key's own encoding;
* ``truncated``  a valid message of the key's type cut short;
* ``wrong_type`` a valid message of another type under the key's encoding;
* ``nonfinite``  a valid message of the key's type with NaN and infinities in
  every floating-point field;
* ``huge``       a valid message with arrays of 200 000 elements (or an image
  that says 4096x4096);
* ``stamp``      a valid message with an absurd stamp (year 2038, or negative).

On the CAN bus (``<ns>/can/vehicle``) it sends random frames (random ids and
data, DLCs over 8) and malformed payloads. The clock gets only payloads that
cannot decode: a well-formed clock message is indistinguishable from the
simulator's (only access control can stop that one; see deployment.md).
``python -m experiments.fuzz --connect tcp/127.0.0.1:7447 --rate 200``.
"""

from __future__ import annotations

import argparse
import math
import threading
import time
from collections import Counter
from collections.abc import Sequence

import numpy as np
import zenoh

from lagr.hosting.argtypes import non_negative_int, positive
from lagr.hosting.session import SessionOptions, add_session_arguments, open_session
from lagr.hosting.signals import stop_on_signals
from lagr.wire import messages
from lagr.wire.keys import Keys

KINDS = ("random", "truncated", "wrong_type", "nonfinite", "huge", "stamp")


def targets(keys: Keys) -> dict[str, str]:
    """Every key some host subscribes to, and the type the host expects there."""
    t = {
        keys.sim_control(): "lagr_msgs/msg/SimControl",
        keys.odom(): "nav_msgs/msg/Odometry",
        keys.hazard(): "lagr_msgs/msg/Hazard",
        keys.goal(): "geometry_msgs/msg/PoseStamped",
        keys.cmd(): "geometry_msgs/msg/TwistStamped",
        keys.can("vehicle"): "lagr_msgs/msg/CanFrame",
    }
    for pair in ("left", "right"):
        t[keys.stereo(pair)] = "lagr_msgs/msg/StereoPair"
        t[keys.terrain(pair)] = "lagr_msgs/msg/TerrainPatch"
        t[keys.traversability(pair)] = "lagr_msgs/msg/TraversabilityPatch"
    return t


def _poison(msg, rng: np.random.Generator, how: str):
    """Fill ``msg``'s float fields with non-finite values, or its arrays with huge ones (in place)."""
    for name in getattr(msg, "__dataclass_fields__", {}):
        value = getattr(msg, name)
        if isinstance(value, float):
            if how == "nonfinite":
                setattr(msg, name, float(rng.choice([math.nan, math.inf, -math.inf])))
        elif isinstance(value, np.ndarray):
            if how == "nonfinite" and value.dtype.kind == "f":  # same length: some arrays are fixed-size
                setattr(msg, name, np.full(len(value) or 4, np.nan, value.dtype))
            elif how == "huge" and value.ndim == 1 and name != "data":
                setattr(msg, name, np.zeros(200_000, value.dtype))
        elif hasattr(value, "__dataclass_fields__") and name != "header":
            _poison(value, rng, how)
    return msg


def garbage(typename: str, kind: str, rng: np.random.Generator) -> bytes:
    try:
        return _garbage(typename, kind, rng)
    except Exception:  # a poisoning the type cannot hold (a fixed-size array resized): plain noise instead
        return rng.integers(0, 256, 64, dtype=np.uint8).tobytes()


def _garbage(typename: str, kind: str, rng: np.random.Generator) -> bytes:
    if kind == "random":
        return rng.integers(0, 256, int(rng.integers(0, 3000)), dtype=np.uint8).tobytes()
    msg = messages.default(typename)
    if kind == "truncated":
        if rng.random() < 0.3:  # now and then cut a long message short, not only a default one
            _poison(msg, rng, "huge")
        full = messages.encode(msg)
        return full[: int(rng.integers(0, max(1, len(full) - 1)))]
    if kind == "wrong_type":
        other = str(rng.choice([t for t in ("nav_msgs/msg/Odometry", "sensor_msgs/msg/Image", "rosgraph_msgs/msg/Clock",
                                           "lagr_msgs/msg/Votes", "geometry_msgs/msg/TwistStamped") if t != typename]))
        return messages.encode(messages.default(other))
    if kind in ("nonfinite", "huge"):
        untouched = messages.encode(msg)
        msg = _poison(msg, rng, kind)
        if messages.encode(msg) == untouched:  # nothing to poison: a default message is a real command,
            return rng.integers(0, 256, 40, dtype=np.uint8).tobytes()  # not garbage; send noise instead
        if kind == "huge" and typename == "lagr_msgs/msg/StereoPair":
            msg.left.height = msg.left.width = msg.right.height = msg.right.width = 4096
        if hasattr(msg, "header"):
            msg.header = messages.header(0.0)
        return messages.encode(msg)
    if kind == "stamp":
        if not hasattr(msg, "header"):  # unstamped types: a default message would be a real command
            return rng.integers(0, 256, 40, dtype=np.uint8).tobytes()
        msg.header.stamp.sec = int(rng.choice([2**31 - 1, -(2**31), 10**9]))
        return messages.encode(msg)
    raise ValueError(kind)


def can_garbage(rng: np.random.Generator) -> bytes:
    if rng.random() < 0.3:
        return rng.integers(0, 256, int(rng.integers(0, 60)), dtype=np.uint8).tobytes()
    return messages.encode(garbage_frame(rng))


def garbage_frame(rng: np.random.Generator):
    frame = messages.default("lagr_msgs/msg/CanFrame", header=messages.header(float(rng.uniform(0, 1e4))))
    # Mostly random ids; some drive commands (the vehicle checks their checksum) and encoder
    # counts (the low-level host drops impossible jumps).
    frame.id = int(rng.integers(0, 2**11)) if rng.random() < 0.8 else int(rng.choice([0x100, 0x202]))
    frame.dlc = int(rng.integers(0, 16))
    frame.data = rng.integers(0, 256, 8, dtype=np.uint8)
    frame.is_error = bool(rng.random() < 0.05)
    return frame


def can_batch_garbage(rng: np.random.Generator) -> bytes:
    """A ``CanFrameBatch`` of garbage frames, or bytes that do not decode as one."""
    if rng.random() < 0.3:
        return rng.integers(0, 256, int(rng.integers(0, 60)), dtype=np.uint8).tobytes()
    frames = [garbage_frame(rng) for _ in range(int(rng.integers(1, 9)))]
    return messages.encode(messages.default("lagr_msgs/msg/CanFrameBatch", frames=frames))


class Fuzzer:
    """Publishes garbage round-robin over the targets at ``rate`` messages per second."""

    def __init__(self, session: zenoh.Session, keys: Keys, rate: float, seed: int = 0) -> None:
        self.session = session
        self.keys = keys
        self.rate = rate
        self.rng = np.random.default_rng(seed)
        self.targets = targets(keys)
        self.publishers = {k: session.declare_publisher(k, encoding=zenoh.Encoding(messages.encoding_for(t)))
                           for k, t in self.targets.items()}
        self.clock_pub = session.declare_publisher(
            keys.clock(), encoding=zenoh.Encoding(messages.encoding_for("rosgraph_msgs/msg/Clock")))
        self.sent: Counter[str] = Counter()
        self.stop = threading.Event()

    def one(self, i: int) -> None:
        keys = list(self.targets)
        key = keys[i % (len(keys) + 1)] if i % (len(keys) + 1) < len(keys) else self.keys.clock()
        if key == self.keys.clock():
            payload = self.rng.integers(0, 256, int(self.rng.integers(0, 7)), dtype=np.uint8).tobytes()
            self.clock_pub.put(payload)  # too short to be a clock message
            self.sent["clock/undecodable"] += 1
            return
        if key == self.keys.can("vehicle"):
            if i % 2:
                self.publishers[key].put(can_batch_garbage(self.rng), encoding=zenoh.Encoding(
                    messages.encoding_for("lagr_msgs/msg/CanFrameBatch")))
                self.sent["can_batch"] += 1
            else:
                self.publishers[key].put(can_garbage(self.rng))
                self.sent["can"] += 1
            return
        kind = KINDS[(i // (len(keys) + 1)) % len(KINDS)]
        self.publishers[key].put(garbage(self.targets[key], kind, self.rng))
        self.sent[kind] += 1

    def run(self, duration_s: float | None = None) -> None:
        start = time.monotonic()
        i = 0
        while not self.stop.is_set():
            if duration_s is not None and time.monotonic() - start >= duration_s:
                return
            self.one(i)
            i += 1
            due = start + i / self.rate
            delay = due - time.monotonic()
            if delay > 0:
                self.stop.wait(delay)

    def close(self) -> None:
        for pub in [*self.publishers.values(), self.clock_pub]:
            pub.undeclare()


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m experiments.fuzz", description=__doc__.split("\n\n")[0])
    p.add_argument("--rate", type=positive, default=200.0, help="messages per second (default 200)")
    p.add_argument("--duration", type=positive, default=None, help="stop after S seconds (default: until Ctrl-C)")
    p.add_argument("--seed", type=non_negative_int, default=0)
    p.add_argument("--ns", default=None)
    add_session_arguments(p)
    args = p.parse_args(argv)
    session = open_session(SessionOptions.from_args(args))
    fuzzer = Fuzzer(session, Keys.resolve(args.ns), args.rate, args.seed)
    try:
        with stop_on_signals(fuzzer.stop.set):  # Ctrl-C or a supervisor's stop: report, then go
            fuzzer.run(args.duration)
    finally:
        print("sent: " + ", ".join(f"{k} {v}" for k, v in sorted(fuzzer.sent.items())), flush=True)
        fuzzer.close()
        session.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
