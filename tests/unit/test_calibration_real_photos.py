"""Calibration on real photographs: OpenCV's chessboard samples, against OpenCV's own sample.

The reference numbers are what OpenCV's calibration sample printed for the
same six photographs (tests/data/chessboard/README.md says where they come
from and under which licence).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from vision.calibration.intrinsics import BoardSpec, calibrate_intrinsics, find_corners
from vision.sources import load_image

DATA = Path(__file__).resolve().parents[1] / "data" / "chessboard"
REPORT = json.loads((DATA / "opencv_sample_report.json").read_text())


def _fit():
    board = BoardSpec(*REPORT["board_inner_corners"], square_mm=REPORT["square_size"])
    images = [load_image(p) for p in sorted(DATA.glob("left*.jpg"))]
    corner_sets = [find_corners(image, board) for image in images]
    assert all(c is not None for c in corner_sets), "the board is found in every photograph"
    rows, cols = images[0].shape[:2]
    return calibrate_intrinsics(corner_sets, board, cols, rows)


def test_real_photographs_give_what_opencvs_sample_reports() -> None:
    fit = _fit()
    k = np.array(fit.intrinsics.camera_matrix).reshape(3, 3)
    # The sample prints 8 to 9 significant digits.
    np.testing.assert_allclose(k, REPORT["camera_matrix"], rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(fit.intrinsics.distortion, REPORT["distortion"], rtol=1e-6, atol=1e-9)
    assert abs(fit.intrinsics.rms_px - REPORT["rms_px"]) < 1e-9
    assert len(fit.view_errors_px) == 6 and max(fit.view_errors_px) < 0.3
