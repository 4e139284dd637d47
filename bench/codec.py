"""Codec figures: encoding and decoding one 320×240 rgb8 stereo pair with camera info."""

from __future__ import annotations

import numpy as np

from bench.figures import Figure, median_ms
from lagr.wire import images, messages


def sample_pair(width: int = 320, height: int = 240):
    rng = np.random.default_rng(0)
    left = rng.integers(0, 255, (height, width, 3), dtype=np.uint8)
    right = rng.integers(0, 255, (height, width, 3), dtype=np.uint8)
    return images.stereo_pair_msg(12.5, "left", left, right, fx=250.0, baseline_m=0.12)


def run(quick: bool = False) -> list[Figure]:
    repeat = 30 if quick else 300
    msg = sample_pair()
    payload = messages.encode(msg)
    encode_ms = median_ms(lambda: messages.encode(msg), repeat)

    def decode_and_view():
        decoded = messages.decode(payload, "lagr_msgs/msg/StereoPair")
        images.image_array(decoded.left)
        images.image_array(decoded.right)

    decode_ms = median_ms(decode_and_view, repeat)
    note = f"payload {len(payload) / 1024:.0f} KiB; median of {repeat}"
    return [
        Figure("codec.stereo_pair_encode_ms", encode_ms, "ms", note=note),
        Figure("codec.stereo_pair_decode_ms", decode_ms, "ms", note="decode plus validated numpy views of both images"),
    ]
