"""A chessboard held in front of the simulated camera: the intrinsics wizard without hardware.

The board (inner corners and squares of a `BoardSpec`, a white margin round
it) is drawn in a 3D pose through a pinhole camera with lens distortion
(an `Intrinsics`): each pixel's ray comes from OpenCV's undistortion of the
pixel grid (computed once per camera), meets the board's plane, and takes
the colour of the square it lands in, edges shaded by how much of the pixel
they cover. Behind the board is the table as the camera sees it, if given.

`BOARD_POSES` is a fixed tour of poses, tilted 20-35 degrees about both axes,
near and far, out to the image's corners: what a careful user would show.
`ChessboardScene` steps through it (`next_pose`) and is a scene that
`SyntheticCamera` can show (`camera.set_scene(ChessboardScene(...))`).

>>> from vision.calibration.intrinsics import Intrinsics, find_corners
>>> cam = Intrinsics.pinhole(500.0, 640, 480, (-0.25, 0.08, 0.0, 0.0, 0.0))
>>> shown = ChessboardScene(cam)
>>> frame = shown.render(np.random.default_rng(0))
>>> frame.shape, find_corners(frame, shown.board).shape
((480, 640, 3), (54, 2))
>>> shown.next_pose(), shown.pose_index, len(BOARD_POSES)
(BoardPose(tilt_x_deg=25.0, tilt_y_deg=5.0, spin_deg=0.0, centre_x=0.5, centre_y=0.5, fill=0.55), 1, 13)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray

from vision.calibration.intrinsics import BoardSpec, Intrinsics
from vision.cv_types import f64
from vision.threshold import BgrImage

WHITE = 245.0
BLACK = 25.0
TABLE_GREY = 95  # behind the board when no table image is given
MARGIN_SQUARES = 1.0  # the white border round the squares, in squares
_RAY_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12)


@dataclass(frozen=True)
class BoardPose:
    """Where the board is: its tilts about its own x and y axes, its spin in its plane, where
    its centre appears (fractions of the image width and height) and how much of the image's
    width the squares span (before tilt)."""

    tilt_x_deg: float
    tilt_y_deg: float
    spin_deg: float = 0.0
    centre_x: float = 0.5
    centre_y: float = 0.5
    fill: float = 0.5

    def placement(self, intrinsics: Intrinsics, board: BoardSpec) -> tuple[NDArray, NDArray]:
        """(R, T): board plane (mm, the first inner corner at the origin) -> camera frame (mm).

        >>> R, T = BoardPose(0.0, 0.0).placement(Intrinsics.pinhole(500.0, 640, 480), BoardSpec(9, 6, 25.0))
        >>> [round(float(v), 3) for v in T]
        [-100.0, -62.5, 390.625]
        """
        fx, fy = intrinsics.focal_px
        cx, cy = intrinsics.principal_point_px
        width_mm = (board.inner_cols + 1) * board.square_mm
        depth = fx * width_mm / (self.fill * intrinsics.cols_px)
        centre = np.array([(self.centre_x * intrinsics.cols_px - cx) / fx * depth,
                           (self.centre_y * intrinsics.rows_px - cy) / fy * depth, depth])
        rx, ry, rz = (math.radians(a) for a in (self.tilt_x_deg, self.tilt_y_deg, self.spin_deg))
        rotation = (cv2.Rodrigues(np.array([0.0, 0.0, rz]))[0] @ cv2.Rodrigues(np.array([0.0, ry, 0.0]))[0]
                    @ cv2.Rodrigues(np.array([rx, 0.0, 0.0]))[0])
        middle = np.array([(board.inner_cols - 1) / 2, (board.inner_rows - 1) / 2, 0.0]) * board.square_mm
        return rotation, centre - rotation @ middle


# Face-on first (to find the board), then tilted ones about both axes, centred, then in each
# corner of the image, nearer and farther.
BOARD_POSES: tuple[BoardPose, ...] = (
    BoardPose(0.0, 0.0, 0.0, 0.5, 0.5, 0.5),
    BoardPose(25.0, 5.0, 0.0, 0.5, 0.5, 0.55),
    BoardPose(-25.0, -5.0, 5.0, 0.5, 0.5, 0.55),
    BoardPose(5.0, 30.0, 0.0, 0.5, 0.5, 0.5),
    BoardPose(-5.0, -30.0, -5.0, 0.5, 0.5, 0.5),
    BoardPose(20.0, 25.0, 10.0, 0.23, 0.26, 0.33),
    BoardPose(-20.0, 25.0, -10.0, 0.77, 0.26, 0.33),
    BoardPose(25.0, -20.0, 5.0, 0.23, 0.74, 0.33),
    BoardPose(-25.0, -25.0, 0.0, 0.77, 0.74, 0.33),
    BoardPose(35.0, 10.0, 0.0, 0.5, 0.45, 0.45),
    BoardPose(10.0, -35.0, 15.0, 0.5, 0.55, 0.45),
    BoardPose(-30.0, 20.0, 0.0, 0.24, 0.5, 0.33),
    BoardPose(20.0, -30.0, -8.0, 0.76, 0.5, 0.33),
)


@lru_cache(maxsize=2)
def _pixel_rays(intrinsics: Intrinsics) -> NDArray[np.float64]:
    """(rows, cols, 3): each pixel centre's ray (x, y, 1) in the camera frame, distortion undone."""
    rows, cols = np.mgrid[0 : intrinsics.rows_px, 0 : intrinsics.cols_px].astype(np.float64)
    pixels = np.stack([cols.ravel(), rows.ravel()], axis=1).reshape(-1, 1, 2)
    normalized = cv2.undistortPoints(pixels, intrinsics.matrix, intrinsics.dist_coeffs,
                                     criteria=_RAY_CRITERIA).reshape(intrinsics.rows_px, intrinsics.cols_px, 2)
    rays = f64(np.concatenate([normalized, np.ones((*normalized.shape[:2], 1))], axis=2))
    rays.setflags(write=False)
    return rays


def _edge(coordinate: NDArray, square_mm: float, pixel_mm: NDArray) -> NDArray:
    """A square wave (+1 / -1 per square) whose edges ramp over one pixel's footprint."""
    phase = coordinate / square_mm
    sign = np.where(np.floor(phase) % 2 == 0, 1.0, -1.0)
    to_line = np.abs(phase - np.round(phase)) * square_mm
    return sign * np.clip(2.0 * to_line / pixel_mm, 0.0, 1.0)


def render_chessboard(
    intrinsics: Intrinsics,
    board: BoardSpec,
    pose: BoardPose,
    background: BgrImage | None = None,
) -> BgrImage:
    """The board in `pose` as the camera sees it, in front of `background` (or a grey table).

    >>> cam = Intrinsics.pinhole(500.0, 64, 48)
    >>> img = render_chessboard(cam, BoardSpec(3, 2, 10.0), BoardPose(0.0, 0.0, fill=0.6))
    >>> img.shape, int(img[0, 0, 0]), int(img[24, 32, 0]) in (25, 245)
    ((48, 64, 3), 95, False)
    """
    rays = _pixel_rays(intrinsics)
    rotation, origin = pose.placement(intrinsics, board)
    normal = rotation[:, 2]
    along = rays @ normal
    with np.errstate(divide="ignore", invalid="ignore"):
        t = float(normal @ origin) / along
    hit = rays * t[:, :, None] - origin
    local = hit @ rotation  # camera frame -> board frame
    u, v = local[:, :, 0], local[:, :, 1]
    # A pixel's footprint on the board: its ray length over the focal length, stretched by the slant.
    slant = np.abs(along) / np.linalg.norm(rays, axis=2)
    pixel_mm = t * np.linalg.norm(rays, axis=2) / intrinsics.focal_px[0] / np.maximum(slant, 0.2)
    s = board.square_mm
    checker = _edge(u + s, s, pixel_mm) * _edge(v + s, s, pixel_mm)
    grey = (WHITE + BLACK) / 2 + (WHITE - BLACK) / 2 * checker
    squares = (u >= -s) & (u <= board.inner_cols * s) & (v >= -s) & (v <= board.inner_rows * s)
    grey = np.where(squares, grey, WHITE)
    margin = (1 + MARGIN_SQUARES) * s
    on_board = (t > 0) & (u >= -margin) & (u <= (board.inner_cols - 1) * s + margin) & (
        v >= -margin) & (v <= (board.inner_rows - 1) * s + margin)
    if background is None:
        image = np.full((intrinsics.rows_px, intrinsics.cols_px, 3), TABLE_GREY, np.uint8)
    else:
        image = np.array(background, np.uint8, copy=True)
        if image.ndim == 2:
            image = np.repeat(image[:, :, None], 3, axis=2)
    image[on_board] = np.clip(grey[on_board], 0, 255).astype(np.uint8)[:, None]
    return image


class ChessboardScene:
    """The board shown to the simulated camera, one pose of `poses` at a time.

    A scene for `SyntheticCamera`: `render(rng)` draws the current pose with
    sensor noise. `background` is the table behind the board: an image or a
    callable giving one (e.g. the simulated world's static picture).
    """

    def __init__(
        self,
        intrinsics: Intrinsics,
        board: BoardSpec | None = None,
        poses: tuple[BoardPose, ...] = BOARD_POSES,
        background: BgrImage | Callable[[], BgrImage] | None = None,
        noise_sigma: float = 2.0,
    ) -> None:
        self.intrinsics = intrinsics
        self.board = board or BoardSpec()
        self.poses = poses
        self.pose_index = 0
        self.background = background
        self.noise_sigma = noise_sigma

    @property
    def pose(self) -> BoardPose:
        return self.poses[self.pose_index]

    def next_pose(self) -> BoardPose:
        """Move the board to the next pose of the tour (after the last, the first again)."""
        self.pose_index = (self.pose_index + 1) % len(self.poses)
        return self.pose

    def render(self, rng: np.random.Generator | None = None) -> BgrImage:
        """One camera frame: the board in the current pose, with fresh sensor noise."""
        background = self.background() if callable(self.background) else self.background
        image = render_chessboard(self.intrinsics, self.board, self.pose, background)
        if self.noise_sigma <= 0:
            return image
        rng = rng or np.random.default_rng()
        noisy = rng.standard_normal(image.shape, dtype=np.float32) * np.float32(self.noise_sigma) + image
        return np.clip(noisy, 0, 255).astype(np.uint8)
