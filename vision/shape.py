"""What a component looks like: fill ratio, aspect ratio, orientation, edge contact, mean colour.

A block seen from above is a filled near-square: its pixels fill the
smallest rotated rectangle around them (fill ratio near 1) and that
rectangle's sides are near equal (aspect ratio near 1), whatever its turn.
A cable is long and thin (high aspect ratio), a bent cable or a ring of
glare-split pixels fills little of its rectangle (low fill ratio), the robot's
base and the table's edge run off the searched area (touches the edge).

The rectangle is OpenCV's minAreaRect of the pixel centres, grown by one
pixel each way: a k x k square of pixels has centres spanning k - 1 but
covers k, so the grown rectangle has the pixels' own extent.

>>> from vision.labeling import label_components
>>> mask = np.zeros((20, 30), bool); mask[2:12, 3:13] = True; mask[15, 0:30] = True
>>> c = label_components(mask)
>>> square, line = measure_shapes(c, np.array([0, 1]), np.zeros((20, 30, 3), np.uint8))
>>> square.fill_ratio, square.aspect_ratio, square.touches_edge
(1.0, 1.0, False)
>>> line.aspect_ratio, line.angle_deg, line.touches_edge
(30.0, 90.0, True)
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from numpy.typing import NDArray

from vision.cv_types import f32
from vision.labeling import Components
from vision.objects import Shape
from vision.threshold import BgrImage


def measure_shape(components: Components, index: int, image_bgr: BgrImage) -> Shape:
    """The Shape of component `index` (label index + 1), its colour read from `image_bgr`.

    `image_bgr` is the searched area (the ROI's crop of the frame), the same
    size as the label image; the edge is that area's border.
    """
    rows, cols = components.labels.shape
    r0, c0, r1, c1 = (int(v) for v in components.bbox_rc[index])
    crop = components.labels[r0 : r1 + 1, c0 : c1 + 1]
    pixels = (crop == index + 1).view(np.uint8)
    # The outline's corners, not every pixel: minAreaRect hulls its points first.
    outline, _ = cv2.findContours(pixels, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    (_, _), (w, h), _ = rect = cv2.minAreaRect(np.concatenate(outline))
    long_px, short_px = max(w, h) + 1.0, min(w, h) + 1.0
    area = float(components.area_px[index])
    fill = min(1.0, area / (long_px * short_px))
    mean = _mean(image_bgr, (r0, c0, r1, c1), pixels)
    return Shape(
        fill_ratio=round(fill, 6),
        aspect_ratio=round(long_px / short_px, 6),
        angle_deg=_long_side_angle_deg(f32(cv2.boxPoints(rect))),
        touches_edge=r0 == 0 or c0 == 0 or r1 == rows - 1 or c1 == cols - 1,
        mean_bgr=mean,
    )


def _mean(image_bgr: BgrImage, box: tuple[int, int, int, int], pixels: NDArray[np.uint8]):
    r0, c0, r1, c1 = box
    mean = cv2.mean(np.ascontiguousarray(image_bgr[r0 : r1 + 1, c0 : c1 + 1]), mask=pixels)
    return (float(mean[0]), float(mean[1]), float(mean[2]))


def measure_shapes(
    components: Components, indices: NDArray[np.int64], image_bgr: BgrImage
) -> list[Shape]:
    """`measure_shape` of each chosen component (indices are label - 1)."""
    return [measure_shape(components, int(i), image_bgr) for i in indices]


def _long_side_angle_deg(corners_xy: NDArray[np.float32]) -> float:
    """The direction of the rectangle's longer side, from the row axis toward the col axis, in [0, 180).

    >>> _long_side_angle_deg(np.array([[0, 0], [10, 0], [10, 2], [0, 2]], np.float32))  # along a row
    90.0
    """
    edge_a = corners_xy[1] - corners_xy[0]
    edge_b = corners_xy[2] - corners_xy[1]
    dx, dy = edge_a if np.hypot(*edge_a) >= np.hypot(*edge_b) else edge_b
    # x is the column, y the row: the angle from the row axis toward the col axis.
    angle = math.degrees(math.atan2(float(dx), float(dy))) % 180.0
    return round(angle, 4) % 180.0
