"""The camera's intrinsics (SH&V chapter 11): camera matrix and lens distortion, OpenCV's model.

>>> parse_board("9x6"), parse_board(" 7X5 ")
(BoardSpec(inner_cols=9, inner_rows=6, square_mm=25.0), BoardSpec(inner_cols=7, inner_rows=5, square_mm=25.0))
>>> parse_board("9by6")
Traceback (most recent call last):
...
vision.calibration.errors.CalibrationError: board: '9by6' is not COLSxROWS of inner corners (e.g. 9x6), each from 2 to 50
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

from rhino.numbers import clip
from vision.calibration.errors import CalibrationError

MAX_BOARD_CORNERS = 50
_BOARD = re.compile(r"\s*(\d{1,3})\s*[xX]\s*(\d{1,3})\s*", re.ASCII)


@dataclass(frozen=True)
class BoardSpec:
    """A chessboard target: its inner corners (columns x rows) and the side of a square (mm)."""

    inner_cols: int = 9
    inner_rows: int = 6
    square_mm: float = 25.0


def parse_board(text: str, square_mm: float = 25.0) -> BoardSpec:
    """A board given as COLSxROWS of inner corners, e.g. "9x6"."""
    match = _BOARD.fullmatch(text)
    if match:
        cols, rows = int(match[1]), int(match[2])
        if 2 <= cols <= MAX_BOARD_CORNERS and 2 <= rows <= MAX_BOARD_CORNERS:
            return replace(BoardSpec(), inner_cols=cols, inner_rows=rows, square_mm=square_mm)
    raise CalibrationError(
        f"board: '{clip(text)}' is not COLSxROWS of inner corners (e.g. 9x6), each from 2 to "
        f"{MAX_BOARD_CORNERS}"
    )


@dataclass(frozen=True)
class Intrinsics:
    """What calibration found: the 3x3 camera matrix (row-major) and k1, k2, p1, p2, k3.

    >>> Intrinsics(640, 480, (500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0)).focal_px
    (500.0, 500.0)
    """

    cols_px: int
    rows_px: int
    camera_matrix: tuple[float, ...]
    distortion: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    rms_px: float = 0.0

    @property
    def focal_px(self) -> tuple[float, float]:
        return (self.camera_matrix[0], self.camera_matrix[4])

    @property
    def principal_point_px(self) -> tuple[float, float]:
        """(c_x, c_y): OpenCV's x is the column, y the row."""
        return (self.camera_matrix[2], self.camera_matrix[5])
