"""The simulated camera as a real one: a pinhole with lens distortion, possibly tilted.

The lab model (vision.camera_model.CameraModel, appendix C.3) is what a camera
looking straight down through an ideal lens sees. A `Lens` says how the
simulated camera differs: `Projection` combines the two and maps both ways,

    world (x_w, y_w) on the block-top plane  ->  lab camera frame (x_c, y_c)
        -> a ray from the camera centre -> OpenCV's pinhole + distortion -> (row, col)

and back: pixel -> undistorted normalized point -> ray -> the block-top plane.

The camera centre sits `height_cm` from the plane point at (x_c, y_c) = (0, 0),
the one the lab model puts at (O_r, O_c); tilting turns the camera about that
point, so it stays in the middle of the image. OpenCV's camera frame is
(X, Y, Z) = (y_c, x_c, -z_c) for the straight-down camera: columns follow y_c,
rows x_c, and Z looks down into the table.

With the ideal lens the map is the lab model's own arithmetic, so the
synthetic images are those of the lab model to the last pixel.

>>> from vision.camera_model import CameraModel, Lens
>>> cam = CameraModel.looking_at(30.0, 0.0, beta_px_per_cm=10.0)
>>> Projection(cam).world_to_image(31.0, 0.0)
(250.0, 320.0)
>>> bent = Projection(cam, Lens(height_cm=80.0, tilt_deg=15.0, distortion=(-0.2, 0.05, 0, 0, 0)))
>>> bent.intrinsics().camera_matrix[:3], [round(float(v), 6) for v in bent.world_to_image(30.0, 0.0)]
((800.0, 0.0, 320.0), [240.0, 320.0])
>>> [round(float(v), 6) for v in bent.image_to_world(*bent.world_to_image(38.0, -12.0))]
[38.0, -12.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray

from vision.calibration.intrinsics import Intrinsics
from vision.camera_model import CameraModel, Lens
from vision.cv_types import f64

# Image -> ray: OpenCV's iterative undistortion, run to convergence (its default of 5
# iterations leaves tenths of a pixel at the corners of a strongly distorted image).
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12)
# Lab camera frame (x_c, y_c, z_c up) -> OpenCV's (X = y_c, Y = x_c, Z = -z_c), a proper rotation.
_LAB_TO_CV = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def _axis_rotation(axis: NDArray[np.float64], angle_rad: float) -> NDArray[np.float64]:
    """Rodrigues' rotation matrix about a unit axis."""
    matrix, _ = cv2.Rodrigues(np.asarray(axis, np.float64) * angle_rad)
    return f64(matrix)


@dataclass(frozen=True)
class Projection:
    """Pixels <-> world points on the block-top plane, for the lab model seen through a lens."""

    camera: CameraModel
    lens: Lens = Lens()

    @property
    def ideal(self) -> bool:
        return self.lens.ideal

    @property
    def rows_px(self) -> int:
        return self.camera.rows_px

    @property
    def cols_px(self) -> int:
        return self.camera.cols_px

    def intrinsics(self) -> Intrinsics:
        """The true camera matrix and distortion: f = beta * height, principal point (O_c, O_r)."""
        cam = self.camera
        f = cam.beta_px_per_cm * self.lens.height_cm
        return Intrinsics(
            cam.cols_px, cam.rows_px,
            (f, 0.0, cam.origin_col_px, 0.0, f, cam.origin_row_px, 0.0, 0.0, 1.0),
            tuple(float(v) for v in self.lens.distortion),
        )

    @cached_property
    def _pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(R, C): lab camera frame -> OpenCV camera frame, and the camera centre (lab frame, cm)."""
        lens = self.lens
        phi = math.radians(lens.tilt_axis_deg)
        tilt = _axis_rotation(np.array([math.cos(phi), math.sin(phi), 0.0]), math.radians(lens.tilt_deg))
        centre = tilt @ np.array([0.0, 0.0, lens.height_cm])
        # The camera's axes are the straight-down camera's, turned by the tilt.
        return _LAB_TO_CV @ tilt.T, centre

    def _lab_xy(self, x_cm, y_cm):
        """World -> the lab camera frame (x_c, y_c), through the lab model's own arithmetic."""
        cam = self.camera
        r, c = cam.world_to_image(x_cm, y_cm)
        return ((r - cam.origin_row_px) / cam.beta_px_per_cm, (c - cam.origin_col_px) / cam.beta_px_per_cm)

    def world_to_image(self, x_cm, y_cm):
        """(row, col) where world point(s) on the block-top plane are seen (floats or arrays)."""
        if self.ideal:
            return self.camera.world_to_image(x_cm, y_cm)
        xc, yc = self._lab_xy(np.asarray(x_cm, np.float64), np.asarray(y_cm, np.float64))
        shape = np.shape(xc)
        points = np.stack([np.ravel(xc), np.ravel(yc), np.zeros(np.size(xc))], axis=1)
        rotation, centre = self._pose
        in_camera = (points - centre) @ rotation.T
        k = self.intrinsics()
        pixels, _ = cv2.projectPoints(in_camera.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), k.matrix,
                                      k.dist_coeffs)
        pixels = pixels.reshape(-1, 2)
        behind = in_camera[:, 2] <= 0
        pixels[behind] = np.nan
        col, row = pixels[:, 0].reshape(shape), pixels[:, 1].reshape(shape)
        if shape == ():
            return float(row), float(col)
        return row, col

    def image_to_world(self, row, col):
        """World (x_w, y_w) in cm of pixel(s) (row, col); NaN where the ray misses the plane."""
        if self.ideal:
            return self.camera.image_to_world(row, col)
        row = np.asarray(row, np.float64)
        col = np.asarray(col, np.float64)
        shape = np.broadcast_shapes(row.shape, col.shape)
        pixels = np.stack([np.broadcast_to(col, shape).ravel(), np.broadcast_to(row, shape).ravel()], axis=1)
        k = self.intrinsics()
        normalized = cv2.undistortPoints(pixels.reshape(-1, 1, 2), k.matrix, k.dist_coeffs,
                                         criteria=_UNDISTORT_CRITERIA).reshape(-1, 2)
        rays_cv = np.concatenate([normalized, np.ones((len(normalized), 1))], axis=1)
        rotation, centre = self._pose
        rays = rays_cv @ rotation  # OpenCV frame -> lab frame (R is orthonormal)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -centre[2] / rays[:, 2]
            t[~(t > 0)] = np.nan  # a ray at or above the horizon never meets the table
        xc = centre[0] + t * rays[:, 0]
        yc = centre[1] + t * rays[:, 1]
        cam = self.camera
        x, y = cam.image_to_world(cam.beta_px_per_cm * xc + cam.origin_row_px,
                                  cam.beta_px_per_cm * yc + cam.origin_col_px)
        x, y = np.reshape(x, shape), np.reshape(y, shape)
        if shape == ():
            return float(x), float(y)
        return x, y

    def scale_px_per_cm(self, x_cm: float, y_cm: float) -> float:
        """How many pixels a centimetre of the plane covers near (x, y) (at most, over directions)."""
        if self.ideal:
            return self.camera.beta_px_per_cm
        r0, c0 = self.world_to_image(x_cm, y_cm)
        steps = [self.world_to_image(x_cm + dx, y_cm + dy) for dx, dy in ((0.5, 0), (0, 0.5))]
        return max(2 * math.hypot(r - r0, c - c0) for r, c in steps)


@lru_cache(maxsize=4)
def pixel_world_cm(view: Projection) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The world (x, y) on the block-top plane under every pixel's centre (read-only, cached).

    >>> x, y = pixel_world_cm(Projection(CameraModel.looking_at(30.0, 0.0, beta_px_per_cm=10.0)))
    >>> x.shape, float(x[240, 320]), float(y[240, 330])
    ((480, 640), 30.0, 1.0)
    """
    rows, cols = np.mgrid[0 : view.rows_px, 0 : view.cols_px].astype(np.float64)
    x, y = view.image_to_world(rows, cols)
    x = np.ascontiguousarray(x)
    y = np.ascontiguousarray(y)
    x.setflags(write=False)
    y.setflags(write=False)
    return x, y
