"""The camera's intrinsics (SH&V chapter 11): camera matrix and lens distortion, OpenCV's model.

A chessboard of known squares seen in several poses gives, per view, the
image points of its inner corners (`find_corners`); OpenCV's calibration
fits the camera matrix and k1, k2, p1, p2, k3 to all views at once
(`calibrate_intrinsics`), and reports each view's reprojection error so a
bad view can be dropped and the fit rerun (`drop_views`). `undistort` then
straightens frames before the pipeline thresholds them.

>>> parse_board("9x6"), parse_board(" 7X5 ")
(BoardSpec(inner_cols=9, inner_rows=6, square_mm=25.0), BoardSpec(inner_cols=7, inner_rows=5, square_mm=25.0))
>>> parse_board("9by6")
Traceback (most recent call last):
...
vision.calibration.errors.CalibrationError: board: '9by6' is not COLSxROWS of inner corners (e.g. 9x6), each from 2 to 50

Worked example: views of a board seen by a known camera give that camera back.

>>> truth = Intrinsics(640, 480, (500.0, 0, 320.0, 0, 500.0, 240.0, 0, 0, 1))
>>> board = BoardSpec(9, 6, 25.0)
>>> views = [project_board(board, truth, (a, b, 0.0), (-100.0, -60.0, 600.0))
...          for a, b in ((0.3, 0.0), (0.0, 0.3), (-0.3, 0.1), (0.1, -0.35))]
>>> fit = calibrate_intrinsics(views, board, 640, 480)
>>> [round(v, 3) for v in fit.intrinsics.camera_matrix[:6]]
[500.0, 0.0, 320.0, 0.0, 500.0, 240.0]
>>> fit.views, max(fit.view_errors_px) < 1e-3
((0, 1, 2, 3), True)
>>> drop_views(fit, views, [2]).views
(0, 1, 3)
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray

from rhino.numbers import clip
from rhino.topics.vision_messages import CameraIntrinsics
from vision.calibration.errors import CalibrationError
from vision.cv_types import u8
from vision.image_header import MIN_IMAGE_SIDE_PX
from vision.threshold import BgrImage, check_image, to_grayscale

MAX_BOARD_CORNERS = 50
MAX_SQUARE_MM = 1000.0
MIN_VIEWS = 3  # OpenCV fits 4 + 5 numbers; fewer views than three leave them poorly determined
_BOARD = re.compile(r"\s*(\d{1,3})\s*[xX]\s*(\d{1,3})\s*", re.ASCII)
# Corner refinement exactly as OpenCV's own calibration sample (samples/python/calibrate.py)
# does it, so a calibration here equals the one that sample reports for the same photographs.
SUBPIX_WINDOW = (5, 5)
SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.1)
NO_DISTORTION = (0.0, 0.0, 0.0, 0.0, 0.0)
DISTORTION_LENGTHS = (4, 5, 8, 12, 14)  # the coefficient counts OpenCV's distortion models take
SAME_POSE_PX = 1.0  # views whose corners all lie this close to another view's show the same pose

CornerSet = NDArray[np.float32]
"""(K, 2) image points of a board's inner corners, x = column, y = row, row by row of the board."""


@dataclass(frozen=True)
class BoardSpec:
    """A chessboard target: its inner corners (columns x rows) and the side of a square (mm).

    >>> BoardSpec(9, 6, -3.0)
    Traceback (most recent call last):
    ...
    vision.calibration.errors.CalibrationError: square size: -3 mm; expected the side of a square in mm, greater than 0 and at most 1000
    """

    inner_cols: int = 9
    inner_rows: int = 6
    square_mm: float = 25.0

    def __post_init__(self) -> None:
        for name, value in (("columns", self.inner_cols), ("rows", self.inner_rows)):
            if isinstance(value, bool) or not isinstance(value, int) or not 2 <= value <= MAX_BOARD_CORNERS:
                raise CalibrationError(
                    f"board: {clip(str(value))} inner-corner {name}; expected a whole number from 2 to "
                    f"{MAX_BOARD_CORNERS}"
                )
        square = self.square_mm
        if isinstance(square, bool) or not isinstance(square, int | float) or not (
            math.isfinite(square) and 0 < square <= MAX_SQUARE_MM
        ):
            raise CalibrationError(
                f"square size: {clip(f'{square:g}' if isinstance(square, float | int) else str(square))} mm; "
                f"expected the side of a square in mm, greater than 0 and at most {MAX_SQUARE_MM:g}"
            )

    @property
    def corner_count(self) -> int:
        return self.inner_cols * self.inner_rows

    @property
    def pattern_size(self) -> tuple[int, int]:
        """(columns, rows) as OpenCV's chessboard functions take it."""
        return (self.inner_cols, self.inner_rows)

    def object_points_mm(self) -> NDArray[np.float32]:
        """The inner corners on the board's plane (z = 0), in mm, in the order OpenCV finds them.

        >>> BoardSpec(3, 2, 10.0).object_points_mm()[:, :2].tolist()
        [[0.0, 0.0], [10.0, 0.0], [20.0, 0.0], [0.0, 10.0], [10.0, 10.0], [20.0, 10.0]]
        """
        points = np.zeros((self.corner_count, 3), np.float32)
        points[:, :2] = np.indices(self.pattern_size).T.reshape(-1, 2)
        points *= np.float32(self.square_mm)
        return points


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


MIN_FOCAL_PX = 1.0  # a camera matrix with a smaller focal length is singular to OpenCV


@dataclass(frozen=True)
class Intrinsics:
    """What calibration found: the 3x3 camera matrix (row-major) and k1, k2, p1, p2, k3.

    Hashable, so the undistortion maps can be cached per calibration.

    >>> cam = Intrinsics(640, 480, (500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0))
    >>> cam.focal_px, cam.principal_point_px
    ((500.0, 500.0), (320.0, 240.0))
    >>> Intrinsics(640, 480, (0.0,) * 9)
    Traceback (most recent call last):
    ...
    vision.calibration.errors.CalibrationError: intrinsics: focal lengths fx = 0, fy = 0 px; expected both at least 1 px
    """

    cols_px: int
    rows_px: int
    camera_matrix: tuple[float, ...]
    distortion: tuple[float, ...] = NO_DISTORTION
    rms_px: float = 0.0

    def __post_init__(self) -> None:
        if len(self.camera_matrix) != 9 or len(self.distortion) not in DISTORTION_LENGTHS:
            raise CalibrationError(
                f"intrinsics: {len(self.camera_matrix)} camera-matrix and {len(self.distortion)} distortion "
                "numbers; expected 9 (3x3, row-major) and 5 (k1, k2, p1, p2, k3; OpenCV also takes 4, 8, "
                "12 or 14)"
            )
        if not all(math.isfinite(v) for v in (*self.camera_matrix, *self.distortion)):
            raise CalibrationError("intrinsics: the camera matrix and distortion must be finite numbers")
        fx, fy = self.focal_px
        # OpenCV inverts K to undistort: a focal under a pixel, or another last row, makes it
        # singular (a cv2.error on every frame), and no camera has one.
        if not (fx >= MIN_FOCAL_PX and fy >= MIN_FOCAL_PX):
            raise CalibrationError(f"intrinsics: focal lengths fx = {fx:g}, fy = {fy:g} px; expected both "
                                   f"at least {MIN_FOCAL_PX:g} px")
        if tuple(self.camera_matrix[6:]) != (0.0, 0.0, 1.0):
            raise CalibrationError("intrinsics: the camera matrix's last row is "
                                   f"{', '.join(f'{v:g}' for v in self.camera_matrix[6:])}; expected 0, 0, 1")
        if not (0 < self.cols_px <= 100_000 and 0 < self.rows_px <= 100_000):
            raise CalibrationError(f"intrinsics: image size {self.cols_px}x{self.rows_px}; expected a "
                                   "positive width and height in pixels")

    @classmethod
    def pinhole(
        cls, focal_px: float, cols_px: int, rows_px: int, distortion: Sequence[float] = NO_DISTORTION
    ) -> Intrinsics:
        """An ideal camera: square pixels, the principal point at the image centre.

        >>> Intrinsics.pinhole(400.0, 640, 480).camera_matrix
        (400.0, 0.0, 320.0, 0.0, 400.0, 240.0, 0.0, 0.0, 1.0)
        """
        f = float(focal_px)
        return cls(cols_px, rows_px, (f, 0.0, cols_px / 2, 0.0, f, rows_px / 2, 0.0, 0.0, 1.0),
                   tuple(float(v) for v in distortion))

    @property
    def focal_px(self) -> tuple[float, float]:
        return (self.camera_matrix[0], self.camera_matrix[4])

    @property
    def principal_point_px(self) -> tuple[float, float]:
        """(c_x, c_y): OpenCV's x is the column, y the row."""
        return (self.camera_matrix[2], self.camera_matrix[5])

    @property
    def matrix(self) -> NDArray[np.float64]:
        """The camera matrix as a 3x3 array."""
        return np.array(self.camera_matrix, np.float64).reshape(3, 3)

    @property
    def dist_coeffs(self) -> NDArray[np.float64]:
        return np.array(self.distortion, np.float64)

    def to_message(self, frame_id: str = "camera") -> CameraIntrinsics:
        """The `/camera/calibration` message (foxglove.CameraCalibration: plumb_bob, or
        rational_polynomial for more than five coefficients).

        The frames are undistorted in place with the same matrix, so P = [K | 0] and R = I.

        >>> m = Intrinsics.pinhole(400.0, 640, 480).to_message()
        >>> m.width, m.height, m.k[:3], m.p[:4], m.d
        (640, 480, (400.0, 0.0, 320.0), (400.0, 0.0, 320.0, 0.0), (0.0, 0.0, 0.0, 0.0, 0.0))
        """
        k = tuple(float(v) for v in self.camera_matrix)
        p = (*k[0:3], 0.0, *k[3:6], 0.0, *k[6:9], 0.0)
        model = "plumb_bob" if len(self.distortion) <= 5 else "rational_polynomial"
        return CameraIntrinsics(width=self.cols_px, height=self.rows_px, k=k, d=tuple(self.distortion),
                                distortion_model=model, p=p, frame_id=frame_id)

    @classmethod
    def from_message(cls, message: CameraIntrinsics, rms_px: float = 0.0) -> Intrinsics:
        """The inverse of `to_message`.

        >>> cam = Intrinsics.pinhole(400.0, 640, 480, (-0.2, 0.05, 0.0, 0.0, 0.0))
        >>> Intrinsics.from_message(cam.to_message()) == cam
        True
        """
        if message.distortion_model not in ("plumb_bob", "rational_polynomial"):
            raise CalibrationError(f"intrinsics: distortion model {clip(message.distortion_model)!r}; "
                                   "expected plumb_bob (k1, k2, p1, p2, k3) or rational_polynomial")
        return cls(message.width, message.height, tuple(message.k), tuple(message.d), rms_px)


def find_corners(image: np.ndarray, board: BoardSpec, fast_check: bool = False) -> CornerSet | None:
    """The board's inner corners in a frame, refined to sub-pixel; None when the board is not all seen.

    Returns (K, 2) float32 image points, x = column and y = row, in OpenCV's order.
    `fast_check` (for a live preview) first asks OpenCV whether a board can be there at
    all: a frame without one is refused in tens of ms, not the half second or more of the
    full search (a board that is found gives the same corners).

    >>> find_corners(np.full((120, 160), 128, np.uint8), BoardSpec()) is None
    True
    >>> find_corners(np.full((120, 160), 128, np.uint8), BoardSpec(), fast_check=True) is None
    True
    """
    gray = to_grayscale(image)
    if min(gray.shape[:2]) < MIN_IMAGE_SIDE_PX:  # OpenCV's search fails on fewer (no board fits there)
        return None
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE  # OpenCV's default
    if fast_check:
        flags |= cv2.CALIB_CB_FAST_CHECK
    found, corners = cv2.findChessboardCorners(gray, board.pattern_size, flags=flags)
    if not found or corners is None or len(corners) != board.corner_count:
        return None
    corners = cv2.cornerSubPix(gray, corners, SUBPIX_WINDOW, (-1, -1), SUBPIX_CRITERIA)
    return corners.reshape(-1, 2).astype(np.float32)


def project_board(
    board: BoardSpec,
    intrinsics: Intrinsics,
    rotation_rad: Sequence[float],
    translation_mm: Sequence[float],
) -> CornerSet:
    """Where a camera sees the board's corners: board pose as a Rodrigues vector and its origin (mm).

    >>> cam = Intrinsics.pinhole(500.0, 640, 480)
    >>> project_board(BoardSpec(2, 2, 10.0), cam, (0, 0, 0), (0, 0, 500.0)).tolist()
    [[320.0, 240.0], [330.0, 240.0], [320.0, 250.0], [330.0, 250.0]]
    """
    points, _ = cv2.projectPoints(
        board.object_points_mm(), np.asarray(rotation_rad, np.float64),
        np.asarray(translation_mm, np.float64), intrinsics.matrix, intrinsics.dist_coeffs,
    )
    return points.reshape(-1, 2).astype(np.float32)


@dataclass(frozen=True, eq=False)
class IntrinsicsFit:
    """A calibration and how well each view agrees with it.

    `views` are the indices (into the corner sets given) that the fit used;
    `view_errors_px[i]` is the RMS reprojection error of view `views[i]`.
    """

    intrinsics: Intrinsics
    view_errors_px: tuple[float, ...]
    views: tuple[int, ...]
    board: BoardSpec

    @property
    def worst_view(self) -> int:
        """The index (into the corner sets) of the view with the largest error."""
        return self.views[int(np.argmax(self.view_errors_px))]

    def views_above(self, max_error_px: float) -> tuple[int, ...]:
        """The views whose error exceeds `max_error_px`: candidates to drop."""
        return tuple(v for v, e in zip(self.views, self.view_errors_px, strict=True) if e > max_error_px)


def _checked_corners(corner_sets: Sequence, board: BoardSpec, cols_px: int, rows_px: int,
                     views: Sequence[int]) -> list[CornerSet]:
    checked = []
    for index in views:
        if not 0 <= index < len(corner_sets):
            raise CalibrationError(f"view {index}: no such view; there are {len(corner_sets)} (0 to "
                                   f"{len(corner_sets) - 1})")
        points = np.asarray(corner_sets[index], np.float32).reshape(-1, 2)
        if len(points) != board.corner_count:
            raise CalibrationError(
                f"view {index}: {len(points)} corners; a {board.inner_cols}x{board.inner_rows} board has "
                f"{board.corner_count}: every view must show the same board"
            )
        inside = np.isfinite(points).all() and (points >= -0.5).all() and (
            points[:, 0] <= cols_px - 0.5).all() and (points[:, 1] <= rows_px - 0.5).all()
        if not inside:
            raise CalibrationError(
                f"view {index}: corners outside the {cols_px}x{rows_px} image; every view must come from "
                "the same camera at the same image size"
            )
        checked.append(points)
    return checked


def _check_poses(image_points: list[CornerSet], board: BoardSpec, chosen: tuple[int, ...]) -> None:
    """Refuse repeats of one pose: OpenCV would fit them with a tiny error and a wrong camera.

    (A board face-on in every view is as bad, but lens distortion makes that hard to tell from
    the corners alone; the wizard's poses and hints ask for tilted views.)
    """
    distinct: list[CornerSet] = []
    for points in image_points:
        if all(np.abs(points - seen).max() > SAME_POSE_PX for seen in distinct):
            distinct.append(points)
    if len(distinct) < MIN_VIEWS:
        raise CalibrationError(
            f"{len(chosen)} views but only {len(distinct)} different pose{'s' if len(distinct) != 1 else ''} "
            f"of the board; calibration needs at least {MIN_VIEWS}: move or tilt the board between views"
        )


def calibrate_intrinsics(
    corner_sets: Sequence,
    board: BoardSpec,
    cols_px: int,
    rows_px: int,
    views: Iterable[int] | None = None,
) -> IntrinsicsFit:
    """OpenCV's calibration (cv2.calibrateCamera, default model) from the views' corners.

    `views` picks the corner sets to use (default: all), so a fit can be rerun
    without the views it marked as bad. Needs at least MIN_VIEWS views of the
    same board at the same image size.
    """
    if not (isinstance(cols_px, int) and isinstance(rows_px, int) and cols_px > 0 and rows_px > 0):
        raise CalibrationError(f"image size {cols_px}x{rows_px}; expected a positive width and height")
    chosen = tuple(range(len(corner_sets))) if views is None else tuple(dict.fromkeys(int(v) for v in views))
    if len(chosen) < MIN_VIEWS:
        raise CalibrationError(
            f"{len(chosen)} view{'s' if len(chosen) != 1 else ''} of the board; calibration needs at least "
            f"{MIN_VIEWS}, in different poses (tilted, near the image corners)"
        )
    image_points = _checked_corners(corner_sets, board, cols_px, rows_px, chosen)
    _check_poses(image_points, board, chosen)
    object_points = [board.object_points_mm()] * len(image_points)
    try:
        rms, matrix, dist, rvecs, tvecs = cv2.calibrateCamera(
            object_points, image_points, (cols_px, rows_px), None, None
        )
    except cv2.error as exc:
        raise CalibrationError(f"calibration failed: {str(exc).strip().splitlines()[-1]}; use views of "
                               "the board in different poses") from None
    numbers = (*matrix.ravel(), *dist.ravel())
    if not all(math.isfinite(v) for v in numbers) or matrix[0, 0] <= 0 or matrix[1, 1] <= 0:
        raise CalibrationError("calibration found no camera that fits these views; use views of the board "
                               "in different poses (tilted by 20 degrees or more)")
    errors = []
    for obj, img, rvec, tvec in zip(object_points, image_points, rvecs, tvecs, strict=True):
        projected, _ = cv2.projectPoints(obj, rvec, tvec, matrix, dist)
        errors.append(float(np.sqrt(np.mean(np.sum((projected.reshape(-1, 2) - img) ** 2, axis=1)))))
    intrinsics = Intrinsics(
        cols_px, rows_px, tuple(float(v) for v in matrix.ravel()),
        tuple(float(v) for v in dist.ravel()[:5]), float(rms),
    )
    return IntrinsicsFit(intrinsics, tuple(errors), chosen, board)


def drop_views(fit: IntrinsicsFit, corner_sets: Sequence, drop: Iterable[int]) -> IntrinsicsFit:
    """The fit rerun without the views in `drop` (indices into `corner_sets`, as `fit.views`)."""
    gone = set(int(v) for v in drop)
    cols, rows = fit.intrinsics.cols_px, fit.intrinsics.rows_px
    return calibrate_intrinsics(corner_sets, fit.board, cols, rows, [v for v in fit.views if v not in gone])


def coverage_grid(
    corner_sets: Iterable, cols_px: int, rows_px: int, cells: tuple[int, int] = (6, 8)
) -> NDArray[np.int64]:
    """How many corners have been seen in each cell of a (rows, cols) grid over the image.

    A good calibration has corners in every cell, the corners of the image most of all.

    >>> coverage_grid([np.array([[10.0, 10.0], [630.0, 470.0], [20.0, 5.0]])], 640, 480, (2, 2)).tolist()
    [[2, 0], [0, 1]]
    """
    grid_rows, grid_cols = cells
    grid = np.zeros((grid_rows, grid_cols), np.int64)
    for corners in corner_sets:
        points = np.asarray(corners, np.float64).reshape(-1, 2)
        points = points[np.isfinite(points).all(axis=1)]
        col = np.clip((points[:, 0] * grid_cols / cols_px).astype(np.int64), 0, grid_cols - 1)
        row = np.clip((points[:, 1] * grid_rows / rows_px).astype(np.int64), 0, grid_rows - 1)
        np.add.at(grid, (row, col), 1)
    return grid


@lru_cache(maxsize=4)
def _undistort_maps(intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """The remap tables of one calibration: built once (tens of ms), then each frame is one remap."""
    return cv2.initUndistortRectifyMap(
        intrinsics.matrix, intrinsics.dist_coeffs, None, intrinsics.matrix,
        (intrinsics.cols_px, intrinsics.rows_px), cv2.CV_16SC2,
    )


def undistort(image: np.ndarray, intrinsics: Intrinsics) -> BgrImage:
    """The frame as a distortion-free camera with the same camera matrix would see it.

    >>> cam = Intrinsics.pinhole(300.0, 64, 48, (-0.3, 0.1, 0.0, 0.0, 0.0))
    >>> frame = np.full((48, 64), 200, np.uint8)
    >>> undistort(frame, cam).shape, int(undistort(frame, cam)[24, 32])
    ((48, 64), 200)
    >>> undistort(np.zeros((10, 10), np.uint8), cam)
    Traceback (most recent call last):
    ...
    vision.calibration.errors.CalibrationError: undistort: the frame is 10x10 px but the calibration is for 64x48; calibrate the camera at the size it streams
    """
    check_image(image, "frame")
    if image.shape[:2] != (intrinsics.rows_px, intrinsics.cols_px):
        raise CalibrationError(
            f"undistort: the frame is {image.shape[1]}x{image.shape[0]} px but the calibration is for "
            f"{intrinsics.cols_px}x{intrinsics.rows_px}; calibrate the camera at the size it streams"
        )
    map1, map2 = _undistort_maps(intrinsics)
    return u8(cv2.remap(image, map1, map2, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE))
