"""The overhead camera: the lab's model of it (appendix C.3 of the manual) and the real lens behind it.

The lab model:

    r = beta * x_c + O_r        [x_c]   [cos th  -sin th] [x_w]   [T_x]
    c = beta * y_c + O_c        [y_c] = [sin th   cos th] [y_w] + [T_y]

so rows grow with x_c and columns with y_c. Knowing these six numbers is what
lets calibration (lab 6.4.2) be checked against the truth. A `Lens` says how
the simulated camera differs from that ideal one (vision.projection maps
through both); vision.scene is what the camera sees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace


@dataclass(frozen=True)
class CameraModel:
    """The six parameters of appendix C.3 plus the image size.

    >>> cam = CameraModel.looking_at(30.0, 0.0, theta_deg=0.0)
    >>> cam.world_to_image(30.0, 0.0), cam.world_to_image(31.0, 0.0)
    ((240.0, 320.0), (254.0, 320.0))
    >>> [round(v, 9) for v in cam.image_to_world(254.0, 320.0)]
    [31.0, 0.0]
    """

    rows_px: int = 480
    cols_px: int = 640
    origin_row_px: float = 240.0  # O_r, the principal point
    origin_col_px: float = 320.0  # O_c
    beta_px_per_cm: float = 14.0
    theta_deg: float = 0.0
    tx_cm: float = 0.0  # origin of the world frame in the camera frame
    ty_cm: float = 0.0

    @classmethod
    def looking_at(
        cls,
        x_cm: float,
        y_cm: float,
        beta_px_per_cm: float = 14.0,
        theta_deg: float = 0.0,
        rows_px: int = 480,
        cols_px: int = 640,
    ) -> CameraModel:
        """A camera whose image centre (O_r, O_c) = (rows/2, cols/2) sees world point (x, y)."""
        th = math.radians(theta_deg)
        # The point maps to (x_c, y_c) = (0, 0): T = -Rz(theta) [x, y].
        tx = -(math.cos(th) * x_cm - math.sin(th) * y_cm)
        ty = -(math.sin(th) * x_cm + math.cos(th) * y_cm)
        return cls(rows_px, cols_px, rows_px / 2, cols_px / 2, beta_px_per_cm, theta_deg, tx, ty)

    def world_to_image(self, x_cm, y_cm):
        """(row, col) in pixels of world point(s) (x_w, y_w) on the table (floats or arrays)."""
        th = math.radians(self.theta_deg)
        xc = math.cos(th) * x_cm - math.sin(th) * y_cm + self.tx_cm
        yc = math.sin(th) * x_cm + math.cos(th) * y_cm + self.ty_cm
        return (
            self.beta_px_per_cm * xc + self.origin_row_px,
            self.beta_px_per_cm * yc + self.origin_col_px,
        )

    def image_to_world(self, row, col):
        """World (x_w, y_w) in cm of pixel(s) (row, col): the inverse of world_to_image."""
        th = math.radians(self.theta_deg)
        xc = (row - self.origin_row_px) / self.beta_px_per_cm - self.tx_cm
        yc = (col - self.origin_col_px) / self.beta_px_per_cm - self.ty_cm
        return (math.cos(th) * xc + math.sin(th) * yc, -math.sin(th) * xc + math.cos(th) * yc)

    def resized(self, rows_px: int, cols_px: int) -> CameraModel:
        """The same view of the table at another resolution (beta and O scale with the width).

        >>> CameraModel().resized(960, 1280).beta_px_per_cm
        28.0
        """
        scale = cols_px / self.cols_px
        return replace(
            self,
            rows_px=rows_px,
            cols_px=cols_px,
            origin_row_px=self.origin_row_px * rows_px / self.rows_px,
            origin_col_px=self.origin_col_px * scale,
            beta_px_per_cm=self.beta_px_per_cm * scale,
        )


@dataclass(frozen=True)
class Lens:
    """The real camera behind the lab model: how far it is, how it is tilted, its lens distortion.

    The camera looks at the point of the block-top plane that the lab model
    puts at the principal point (O_r, O_c), from `height_cm` away (its height
    when it looks straight down), its optical axis tilted `tilt_deg` from the
    vertical about an axis in the plane at `tilt_axis_deg` from the image's row
    axis (x_c). Its focal length is beta * height_cm, so at the image centre
    it sees the table at the lab model's scale. `distortion` is OpenCV's
    k1, k2, p1, p2, k3. The default is the ideal camera of appendix C.3.

    >>> Lens().ideal, Lens(tilt_deg=10.0).ideal
    (True, False)
    """

    height_cm: float = 100.0
    tilt_deg: float = 0.0
    tilt_axis_deg: float = 0.0
    distortion: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)

    @property
    def ideal(self) -> bool:
        """Straight down and undistorted: exactly the lab model (appendix C.3)."""
        return self.tilt_deg == 0 and not any(self.distortion)
