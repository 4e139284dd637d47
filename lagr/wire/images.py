"""Images and stereo pairs on the wire: numpy arrays <-> ROS messages.

The simulator (and a camera driver) build ``lagr_msgs/StereoPair`` with
:func:`stereo_pair_msg`; the eyes read them back with :func:`image_array`,
which checks size and encoding and raises :class:`ImageError` rather than
hand a host a wrongly shaped array.
"""

from __future__ import annotations

import numpy as np

from lagr.wire import messages

ENCODINGS = {"rgb8": (np.uint8, 3), "bgr8": (np.uint8, 3), "mono8": (np.uint8, 1), "32FC1": (np.float32, 1)}


class ImageError(ValueError):
    """An image message whose size or encoding does not fit its data."""


def image_msg(array: np.ndarray, t: float, frame_id: str, encoding: str = "rgb8"):
    dtype, channels = ENCODINGS[encoding]
    array = np.ascontiguousarray(array, dtype=dtype)
    height, width = array.shape[:2]
    step = width * channels * array.itemsize
    return messages.default(
        "sensor_msgs/msg/Image",
        header=messages.header(t, frame_id),
        height=height,
        width=width,
        encoding=encoding,
        is_bigendian=0,
        step=step,
        data=array.reshape(-1).view(np.uint8),
    )


def image_array(msg, expect_encoding: str | None = None, expect_size: tuple[int, int] | None = None) -> np.ndarray:
    """The image as an array (H×W×C, or H×W for one channel), validated."""
    if msg.encoding not in ENCODINGS:
        raise ImageError(f"unsupported image encoding {msg.encoding!r}")
    if expect_encoding and msg.encoding != expect_encoding:
        raise ImageError(f"expected {expect_encoding} image, got {msg.encoding}")
    if expect_size and (msg.width, msg.height) != tuple(expect_size):
        raise ImageError(f"expected {expect_size[0]}x{expect_size[1]} image, got {msg.width}x{msg.height}")
    dtype, channels = ENCODINGS[msg.encoding]
    itemsize = np.dtype(dtype).itemsize
    if msg.width == 0 or msg.height == 0 or msg.step != msg.width * channels * itemsize:
        raise ImageError(f"image step {msg.step} does not fit {msg.width}x{msg.height} {msg.encoding}")
    data = np.asarray(msg.data, dtype=np.uint8)
    if data.size != msg.step * msg.height:
        raise ImageError(f"image data has {data.size} bytes, expected {msg.step * msg.height}")
    shape = (msg.height, msg.width) if channels == 1 else (msg.height, msg.width, channels)
    return data.view(dtype).reshape(shape)


def camera_info_msg(t: float, frame_id: str, width: int, height: int, fx: float, baseline_m: float = 0.0,
                    is_right: bool = False):
    """CameraInfo of a rectified pinhole camera; the right camera's P carries −fx·B."""
    cx, cy = (width - 1) / 2.0, (height - 1) / 2.0
    tx = -fx * baseline_m if is_right else 0.0
    return messages.default(
        "sensor_msgs/msg/CameraInfo",
        header=messages.header(t, frame_id),
        height=height,
        width=width,
        distortion_model="plumb_bob",
        d=np.zeros(5),
        k=np.array([fx, 0, cx, 0, fx, cy, 0, 0, 1], dtype=np.float64),
        r=np.eye(3).reshape(-1),
        p=np.array([fx, 0, cx, tx, 0, fx, cy, 0, 0, 0, 1, 0], dtype=np.float64),
    )


def stereo_pair_msg(t: float, pair: str, left: np.ndarray, right: np.ndarray, fx: float, baseline_m: float,
                    left_in_base=None, encoding: str = "rgb8"):
    height, width = left.shape[:2]
    frame_left, frame_right = f"{pair}_left_optical", f"{pair}_right_optical"
    return messages.default(
        "lagr_msgs/msg/StereoPair",
        header=messages.header(t, pair),
        left=image_msg(left, t, frame_left, encoding),
        right=image_msg(right, t, frame_right, encoding),
        left_info=camera_info_msg(t, frame_left, width, height, fx),
        right_info=camera_info_msg(t, frame_right, width, height, fx, baseline_m, is_right=True),
        left_in_base=left_in_base if left_in_base is not None else messages.default("geometry_msgs/msg/Pose"),
        baseline_m=baseline_m,
    )
