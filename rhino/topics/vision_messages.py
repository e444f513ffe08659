"""The camera's messages on the topic bus (labs 5 and 6): frames, the objects seen, the calibrations.

Frozen dataclasses in the lab's units, as `rhino.topics.messages` (pixels as row/col, world
points in cm); the bus stamps each publication, and the conversion to Foxglove's conventions
happens in `recordings/`.

>>> VisionObjects(objects=()).objects
()
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, eq=False)
class CameraFrame:
    """`/camera/image/compressed`: one camera image, BGR uint8 of shape (rows, cols, 3).

    The recorder compresses it: JPEG by default, PNG (lossless) when
    `captured` is True, i.e. the user took it on purpose (calibration).
    Compared by value of the pixels, so the array must not be changed after
    publishing.
    """

    image_bgr: np.ndarray = field(repr=False)
    frame_id: str = "camera"
    captured: bool = False

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CameraFrame):
            return NotImplemented
        return (
            self.frame_id == other.frame_id
            and self.captured == other.captured
            and self.image_bgr.shape == other.image_bgr.shape
            and bool(np.array_equal(self.image_bgr, other.image_bgr))
        )

    __hash__ = None  # type: ignore[assignment]  # unhashable, as __eq__ by pixels wants; mypy types __hash__ as a method only


@dataclass(frozen=True)
class DetectedObject:
    """One labelled object: centroid (row, col), area (px) and, once calibrated, world xy (cm)."""

    label: int
    centroid_row: float
    centroid_col: float
    area_px: int
    colour: str = ""
    world_xy_cm: tuple[float, float] | None = None


@dataclass(frozen=True)
class VisionObjects:
    """`/vision/objects`: what the lab 5/6 pipeline found in one frame."""

    objects: tuple[DetectedObject, ...]
    threshold: int | None = None
    # What the live Vision pane showed with these objects, so a replay shows the same
    # (issue 15); a recording made before they were recorded has the defaults (source "").
    source: str = ""  # the camera's description, as the pane's first line
    min_area_px: int | None = None  # the noise threshold used (automatic or chosen)
    min_area_auto: bool = True
    noise_count: int | None = None  # components dropped as noise
    threshold_mode: str = "otsu"
    objects_filter: str = "any"
    color_mode: bool = False
    roi_rc: tuple[int, int, int, int] | None = None  # the ROI searched, when one was on
    undistort: bool = False
    fixed_threshold: int | None = None
    max_area_px: int | None = None
    block_edge_px: float | None = None
    histogram: tuple[int, ...] = ()  # the grey histogram over the ROI (256 counts; the pane draws it)

    @property
    def settings_recorded(self) -> bool:
        """Whether the pipeline's settings are in the message (False: an older recording)."""
        return bool(self.source)


@dataclass(frozen=True)
class TableCalibration:
    """`/vision/table_calibration`: lab 6's pixel -> table mapping (manual C.3).

    (o_row, o_col) the principal point, beta the scale (px per cm), theta the
    rotation between world and camera frames, (tx, ty) the world origin in the
    camera frame.
    """

    o_row: float
    o_col: float
    beta_px_per_cm: float
    theta_deg: float
    tx_cm: float
    ty_cm: float
    # What the pane showed of the calibration (0: an older recording, which lacks them).
    rows_px: int = 0
    cols_px: int = 0
    block_top_cm: float = 0.0
    rms_cm: float = 0.0


@dataclass(frozen=True)
class TableHomography:
    """`/vision/table_homography`: a pixel -> table homography, when the lab model does not fit.

    `h` is the 3x3 matrix, row-major, with [x_w, y_w, 1] ~ H [row, col, 1] (cm
    on the plane at `block_top_cm`); `rms_cm` the RMS residual of its points.
    """

    h: tuple[float, ...]
    rms_cm: float = 0.0
    block_top_cm: float = 0.0


@dataclass(frozen=True)
class CameraIntrinsics:
    """`/camera/calibration`: pinhole intrinsics, OpenCV's model (foxglove.CameraCalibration).

    `k` is the 3x3 matrix, `r` 3x3 and `p` 3x4, all row-major; `d` the distortion.
    """

    width: int
    height: int
    k: tuple[float, ...]
    d: tuple[float, ...] = ()
    distortion_model: str = "plumb_bob"
    r: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    p: tuple[float, ...] = ()
    frame_id: str = "camera"
