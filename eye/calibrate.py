"""``lagr calibrate stereo``: a real stereo pair's calibration file from chessboard image pairs, with OpenCV.

    lagr calibrate stereo 'left/*.png' 'right/*.png' --board 9x6 --square 0.025 --out calib.yaml \
        --mount 0.05,0.06,1.0,-1.780,0,-1.221

Each pair is one picture of a chessboard from both cameras at once, the board
tilted and placed differently in each (fifteen to thirty pairs over the whole
image). ``--board`` counts the board's *inner* corners (a board of 10 × 7
squares has 9 × 6), ``--square`` is a square's side in metres. The corners are
found (``findChessboardCorners``) and refined (``cornerSubPix``), the two
cameras calibrated together (``stereoCalibrate``) and rectified
(``stereoRectify``); the RMS reprojection error and the baseline are printed,
and the file written is the one ``python -m eye --source video --calibration``
reads (K, D, R, P per camera and the mount). ``--mount X,Y,Z,ROLL,PITCH,YAW``
is the rectified left camera's optical frame in ``base_link``, as measured on
the robot.
"""

from __future__ import annotations

import argparse
import glob
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import yaml

from lagr.hosting.argtypes import float_tuple, image_size, positive

MIN_PAIRS = 6  # fewer leave the intrinsics to noise; OpenCV's own minimum is one
# a camera 1 m up looking straight ahead: x right, y down, z forward in base_link (x ahead, z up)
LEVEL_MOUNT = (0.0, 0.0, 1.0, -math.pi / 2, 0.0, -math.pi / 2)
_SUBPIX = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)


class CalibrationFailed(ValueError):
    """The images cannot give a calibration; the message says why in one line."""


@dataclass
class StereoResult:
    size: tuple[int, int]
    rms_px: float
    baseline_m: float
    pairs_used: int
    pairs_given: int
    K: tuple[np.ndarray, np.ndarray]
    D: tuple[np.ndarray, np.ndarray]
    R: tuple[np.ndarray, np.ndarray]  # rectification rotations
    P: tuple[np.ndarray, np.ndarray]  # rectified projections


def board_points(board: tuple[int, int], square_m: float) -> np.ndarray:
    cols, rows = board
    grid = np.zeros((rows * cols, 3), np.float32)
    grid[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square_m
    return grid


def _corners(image: np.ndarray, board: tuple[int, int]) -> np.ndarray | None:
    grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    found, corners = cv2.findChessboardCorners(grey, board, cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE)
    if not found:
        return None
    return cv2.cornerSubPix(grey, corners, (5, 5), (-1, -1), _SUBPIX)


def calibrate_pairs(pairs: Sequence[tuple[np.ndarray, np.ndarray]], board: tuple[int, int],
                    square_m: float) -> StereoResult:
    """Calibrate and rectify a stereo pair from images of a chessboard; CalibrationFailed if they cannot."""
    if not pairs:
        raise CalibrationFailed("no image pairs")
    size = (pairs[0][0].shape[1], pairs[0][0].shape[0])
    objects, lefts, rights = [], [], []
    for left, right in pairs:
        if (left.shape[1], left.shape[0]) != size or (right.shape[1], right.shape[0]) != size:
            raise CalibrationFailed(f"every image must be {size[0]}x{size[1]} like the first")
        a, b = _corners(left, board), _corners(right, board)
        if a is not None and b is not None:
            objects.append(board_points(board, square_m))
            lefts.append(a)
            rights.append(b)
    if len(objects) < MIN_PAIRS:
        raise CalibrationFailed(f"the {board[0]}x{board[1]} board was found in both images of only {len(objects)} "
                                f"of {len(pairs)} pairs; at least {MIN_PAIRS} are needed (is --board the count of "
                                "inner corners? is the whole board in both pictures?)")
    _, k1, d1 = cv2.calibrateCamera(objects, lefts, size, None, None)[:3]
    _, k2, d2 = cv2.calibrateCamera(objects, rights, size, None, None)[:3]
    rms, k1, d1, k2, d2, rotation, translation, _, _ = cv2.stereoCalibrate(
        objects, lefts, rights, k1, d1, k2, d2, size, flags=cv2.CALIB_USE_INTRINSIC_GUESS,
        criteria=(cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-6))
    r1, r2, p1, p2, *_ = cv2.stereoRectify(k1, d1, k2, d2, size, rotation, translation, alpha=0)
    return StereoResult(size, float(rms), float(np.linalg.norm(translation)), len(objects), len(pairs),
                        (k1, k2), (d1, d2), (r1, r2), (p1, p2))


def calibration_file(result: StereoResult, mount: tuple[float, ...]) -> str:
    """The calibration file the eye reads (``eye.video_source.load_calibration``)."""
    def row(matrix: np.ndarray) -> list[float]:
        return [round(float(v), 6) for v in np.asarray(matrix).ravel()]

    data = {
        "image_size": list(result.size),
        "left": {"K": row(result.K[0]), "D": row(result.D[0]), "R": row(result.R[0]), "P": row(result.P[0])},
        "right": {"K": row(result.K[1]), "D": row(result.D[1]), "R": row(result.R[1]), "P": row(result.P[1])},
        "left_in_base": {"xyz": list(mount[:3]), "rpy": list(mount[3:])},
    }
    header = (f"# lagr calibrate stereo: {result.pairs_used} of {result.pairs_given} pairs, RMS reprojection "
              f"{result.rms_px:.3f} px, baseline {result.baseline_m:.4f} m\n")
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def _read(paths: list[str]) -> list[np.ndarray]:
    images = []
    for path in paths:
        image = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise CalibrationFailed(f"{path}: not an image OpenCV can read")
        images.append(image)
    return images


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="lagr calibrate", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="what", required=True, metavar="WHAT")
    stereo = sub.add_parser("stereo", help="a stereo pair's calibration file from chessboard pairs")
    stereo.add_argument("left", help="glob of the left camera's images, e.g. 'left/*.png' (quoted)")
    stereo.add_argument("right", help="glob of the right camera's images, in the same order")
    stereo.add_argument("--board", type=image_size((3, 3), (50, 50), "--board"), required=True, metavar="COLSxROWS",
                        help="inner corners of the chessboard, e.g. 9x6")
    stereo.add_argument("--square", type=positive, required=True, metavar="M", help="a square's side, metres")
    stereo.add_argument("--out", type=Path, required=True, metavar="FILE.yaml", help="calibration file to write")
    stereo.add_argument("--mount", type=float_tuple(6, "--mount"), default=LEVEL_MOUNT,
                        metavar="X,Y,Z,ROLL,PITCH,YAW",
                        help="the left camera in base_link, metres and radians (default: 1 m up, looking ahead)")
    args = parser.parse_args(argv)
    left, right = sorted(glob.glob(args.left)), sorted(glob.glob(args.right))
    try:
        if not left or len(left) != len(right):
            raise CalibrationFailed(f"{len(left)} left and {len(right)} right images: need the same number, "
                                    "at least one, in the same order")
        result = calibrate_pairs(list(zip(_read(left), _read(right), strict=True)), args.board, args.square)
    except CalibrationFailed as exc:
        print(f"lagr calibrate: error: {exc}", file=sys.stderr)
        return 2
    args.out.write_text(calibration_file(result, args.mount))
    print(f"{result.pairs_used} of {result.pairs_given} pairs used; RMS reprojection error {result.rms_px:.3f} px; "
          f"baseline {result.baseline_m:.4f} m; focal length {result.P[0][0, 0]:.1f} px (rectified)")
    if args.mount == LEVEL_MOUNT:
        print("left_in_base is the default (1 m up, looking ahead): give --mount with the measured mount")
    print(f"wrote {args.out}")
    return 0
