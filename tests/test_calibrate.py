"""``lagr calibrate stereo`` on chessboard pairs it did not make: pictures rendered here through known
intrinsics and a known baseline; the recovered ones within 1 %, and the file is the one the eye reads."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from eye.calibrate import CalibrationFailed, board_points, calibrate_pairs, calibration_file, main
from eye.video_source import load_calibration

BOARD, SQUARE = (9, 6), 0.03
WIDTH, HEIGHT, FX, BASELINE = 640, 480, 420.0, 0.12
K = np.array([[FX, 0, 319.5], [0, FX, 239.5], [0, 0, 1]])
PX_PER_SQUARE = 40


def board_texture() -> np.ndarray:
    """The printed board: (cols+1) x (rows+1) squares with a white margin of one square."""
    cols, rows = BOARD[0] + 1, BOARD[1] + 1
    squares = (np.add.outer(np.arange(rows + 2), np.arange(cols + 2)) % 2) * 255
    squares[0, :] = squares[-1, :] = squares[:, 0] = squares[:, -1] = 255
    return np.kron(squares, np.ones((PX_PER_SQUARE, PX_PER_SQUARE))).astype(np.uint8)


def render(texture: np.ndarray, rvec: np.ndarray, tvec: np.ndarray, camera_x: float) -> np.ndarray:
    """The board (its first inner corner at the board frame's origin) seen by a camera at x = camera_x."""
    rotation = cv2.Rodrigues(rvec)[0]
    # texture pixel -> board metres (the first inner corner is two squares in from the texture's corner)
    s = SQUARE / PX_PER_SQUARE
    to_board = np.array([[s, 0, -2 * SQUARE], [0, s, -2 * SQUARE], [0, 0, 1]])
    t = tvec - np.array([camera_x, 0.0, 0.0])
    homography = K @ np.column_stack([rotation[:, 0], rotation[:, 1], t]) @ to_board
    return cv2.warpPerspective(texture, homography, (WIDTH, HEIGHT), flags=cv2.INTER_AREA, borderValue=160)


def pairs(n: int = 14, seed: int = 3) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    texture = board_texture()
    centre = board_points(BOARD, SQUARE).mean(axis=0)
    out = []
    for _ in range(n):
        rvec = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3)])
        rotation = cv2.Rodrigues(rvec)[0]
        at = np.array([rng.uniform(-0.12, 0.18), rng.uniform(-0.08, 0.08), rng.uniform(0.55, 0.9)])
        tvec = at - rotation @ centre  # the board's centre at ``at`` in the left camera
        out.append((render(texture, rvec, tvec, 0.0), render(texture, rvec, tvec, BASELINE)))
    return out


@pytest.fixture(scope="module")
def result():
    return calibrate_pairs(pairs(), BOARD, SQUARE)


def test_the_baseline_and_focal_length_come_back_within_one_percent(result):
    assert result.pairs_used >= 12
    assert result.baseline_m == pytest.approx(BASELINE, rel=0.01)
    assert result.K[0][0, 0] == pytest.approx(FX, rel=0.01) and result.K[1][1, 1] == pytest.approx(FX, rel=0.01)
    assert result.rms_px < 0.5


def test_the_file_written_is_the_one_the_eye_reads(result, tmp_path):
    path = tmp_path / "calib.yaml"
    path.write_text(calibration_file(result, (0.05, 0.06, 1.0, -1.78, 0.0, -1.22)))
    loaded = load_calibration(path)
    assert loaded.size == (WIDTH, HEIGHT)
    assert loaded.rectified.baseline == pytest.approx(BASELINE, rel=0.01)
    assert loaded.rectified.fx == pytest.approx(result.P[0][0, 0], rel=1e-4), "the rectified focal length"


def test_too_few_usable_pairs_are_refused_in_one_line():
    blank = np.full((HEIGHT, WIDTH), 128, np.uint8)
    with pytest.raises(CalibrationFailed) as refused:
        calibrate_pairs([*pairs(3), (blank, blank)], BOARD, SQUARE)
    message = str(refused.value)
    assert "found in both images of only 3 of 4 pairs; at least 6 are needed" in message and "\n" not in message


def test_the_command_writes_the_file_and_refuses_a_mismatch(tmp_path, capsys):
    for i, (left, right) in enumerate(pairs(8)):
        cv2.imwrite(str(tmp_path / f"left_{i:02d}.png"), left)
        cv2.imwrite(str(tmp_path / f"right_{i:02d}.png"), right)
    out = tmp_path / "calib.yaml"
    assert main(["stereo", str(tmp_path / "left_*.png"), str(tmp_path / "right_*.png"), "--board", "9x6",
                 "--square", "0.03", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "8 of 8 pairs used" in printed and "baseline 0.1" in printed and out.exists()
    assert math.isfinite(load_calibration(out).rectified.baseline)
    assert main(["stereo", str(tmp_path / "left_*.png"), str(tmp_path / "nothing_*.png"), "--board", "9x6",
                 "--square", "0.03", "--out", str(out)]) == 2
    assert "8 left and 0 right images" in capsys.readouterr().err
