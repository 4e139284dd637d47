"""Real cameras: a stereo pair read with OpenCV ``VideoCapture`` and rectified
with a calibration file, instead of the stereo stream on Zenoh.

Each camera is anything ``VideoCapture`` opens: a device index (``0``), a
device path (``/dev/video2``), a video file, an image sequence
(``left_%04d.png``) or a GStreamer/RTSP URL. Frames are stamped in the
host's clock when read; a pair whose two reads are further apart than
``max_skew_s`` is dropped (the cameras are not synchronised enough).

The calibration file (YAML; an example ships as
``eye/calibration_example.yaml``) holds what OpenCV's ``stereoCalibrate`` +
``stereoRectify`` produce::

    image_size: [320, 240]          # width, height of the raw images
    left:                           # K (3x3), D (distortion), R (3x3 rectification), P (3x4 projection)
      K: [fx, 0, cx, 0, fy, cy, 0, 0, 1]
      D: [k1, k2, p1, p2, k3]
      R: [1, 0, 0, 0, 1, 0, 0, 0, 1]
      P: [fx', 0, cx', 0, 0, fy', cy', 0, 0, 0, 1, 0]
    right: {K: [...], D: [...], R: [...], P: [..., -fx' * baseline, ...]}
    left_in_base:                   # the rectified left camera's optical frame in base_link
      xyz: [0.05, 0.06, 1.0]        # metres
      rpy: [-1.780, 0.0, -1.221]    # radians, roll-pitch-yaw (fixed axes x, y, z)

The baseline is taken from the right camera's P (``P[3] = -fx' · B``).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import yaml

from eye.processor import Calibration


class CalibrationError(ValueError):
    """A calibration file that cannot be used; the message names file and field."""


@dataclass
class StereoCalibration:
    size: tuple[int, int]
    maps: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
    rectified: Calibration


def _matrix(node: dict, key: str, shape: tuple[int, ...], where: str) -> np.ndarray:
    if key not in node:
        raise CalibrationError(f"{where}.{key}: missing")
    try:
        values = np.array(node[key], dtype=np.float64)
    except (TypeError, ValueError):
        raise CalibrationError(f"{where}.{key}: must be a list of numbers") from None
    if values.size != int(np.prod(shape)) or not np.isfinite(values).all():
        raise CalibrationError(f"{where}.{key}: needs {int(np.prod(shape))} finite numbers, got {values.size}")
    return values.reshape(shape)


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), \
        math.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def load_calibration(path: str | Path) -> StereoCalibration:
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise CalibrationError(f"{path}: cannot read: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise CalibrationError(f"{path}: YAML syntax error: {exc}") from None
    try:
        if not isinstance(data, dict):
            raise CalibrationError("(top level): must be a mapping")
        size = data.get("image_size")
        if not (isinstance(size, list) and len(size) == 2 and all(isinstance(v, int) and v > 0 for v in size)):
            raise CalibrationError("image_size: must be [width, height] in pixels")
        cams = {}
        for side in ("left", "right"):
            node = data.get(side)
            if not isinstance(node, dict):
                raise CalibrationError(f"{side}: missing")
            cams[side] = {"K": _matrix(node, "K", (3, 3), side), "R": _matrix(node, "R", (3, 3), side),
                          "P": _matrix(node, "P", (3, 4), side),
                          "D": np.array(node.get("D", [0, 0, 0, 0, 0]), dtype=np.float64)}
        mount = data.get("left_in_base")
        if not isinstance(mount, dict):
            raise CalibrationError("left_in_base: missing")
        xyz = _matrix(mount, "xyz", (3,), "left_in_base")
        rpy = _matrix(mount, "rpy", (3,), "left_in_base")
    except CalibrationError as exc:
        raise CalibrationError(f"{path}: {exc}") from None
    p_left, p_right = cams["left"]["P"], cams["right"]["P"]
    fx = p_left[0, 0]
    baseline = -p_right[0, 3] / p_right[0, 0] if p_right[0, 0] else 0.0
    if fx <= 0 or baseline <= 0:
        raise CalibrationError(f"{path}: right.P: P[0][3] must be -fx * baseline with a positive baseline")
    width, height = size
    maps = tuple(
        cv2.initUndistortRectifyMap(c["K"], c["D"], c["R"], c["P"][:, :3], (width, height), cv2.CV_32FC1)
        for c in (cams["left"], cams["right"])
    )
    mount_t = np.eye(4)
    mount_t[:3, :3] = rpy_matrix(*rpy)
    mount_t[:3, 3] = xyz
    rectified = Calibration(width, height, float(fx), float(p_left[0, 2]), float(p_left[1, 2]), float(baseline),
                            mount_t)
    return StereoCalibration((width, height), maps, rectified)


def _open(source: str) -> cv2.VideoCapture:
    capture = cv2.VideoCapture(int(source) if source.isdigit() else source)
    if not capture.isOpened():
        raise CalibrationError(f"cannot open camera or video {source!r}")
    return capture


class VideoStereoSource:
    """Reads, rectifies and stamps pairs on a thread; hands each to ``on_pair``."""

    def __init__(self, left: str, right: str, calibration: StereoCalibration, now: Callable[[], float],
                 on_pair: Callable, max_skew_s: float = 0.02, loop: bool = False, fps: float = 0.0) -> None:
        self.sources = (left, right)
        self.captures = (_open(left), _open(right))
        for source, capture in zip(self.sources, self.captures, strict=True):
            size = (int(capture.get(cv2.CAP_PROP_FRAME_WIDTH)), int(capture.get(cv2.CAP_PROP_FRAME_HEIGHT)))
            if all(size) and size != tuple(calibration.size):  # 0 x 0: the backend cannot tell before a frame
                raise CalibrationError(f"camera {source!r} gives {size[0]}x{size[1]} frames; the calibration is "
                                       f"for {calibration.size[0]}x{calibration.size[1]}: the image size is not "
                                       "the camera's")
        self.calibration = calibration
        self.now = now
        self.on_pair = on_pair
        self.max_skew_s = max_skew_s
        self.loop = loop
        self.period = 1.0 / fps if fps > 0 else 0.0
        self.read = self.dropped = 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, name="video-source", daemon=True)

    def start(self) -> None:
        self.thread.start()

    def _grab(self) -> tuple[np.ndarray, np.ndarray, float] | None:
        frames, stamps = [], []
        for capture in self.captures:
            ok, frame = capture.read()
            stamps.append(self.now())
            if not ok:
                return None
            frames.append(frame)
        if stamps[1] - stamps[0] > self.max_skew_s:
            self.dropped += 1
            return frames[0], frames[1], math.nan
        return frames[0], frames[1], 0.5 * (stamps[0] + stamps[1])

    def _run(self) -> None:
        width, height = self.calibration.size
        next_read = time.monotonic()
        while not self.stop.is_set():
            if self.period:
                next_read += self.period
                if self.stop.wait(max(0.0, next_read - time.monotonic())):
                    return
            grabbed = self._grab()
            if grabbed is None:
                if not self.loop:
                    return
                self.captures = (_open(self.sources[0]), _open(self.sources[1]))
                continue
            left, right, stamp = grabbed
            if math.isnan(stamp):
                continue
            if left.shape[1::-1] != (width, height) or right.shape[1::-1] != (width, height):
                self.dropped += 1
                continue
            rect = [cv2.cvtColor(cv2.remap(img, mx, my, cv2.INTER_LINEAR), cv2.COLOR_BGR2RGB)
                    for img, (mx, my) in zip((left, right), self.calibration.maps, strict=True)]
            self.read += 1
            self.on_pair(stamp, rect[0], rect[1], self.calibration.rectified)

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=2.0)
        for capture in self.captures:
            capture.release()
