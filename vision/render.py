"""Drawing: the associated-objects view, crosshairs over centroids, the annotated frame."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from vision.cv_types import u8
from vision.labeling import LabelImage
from vision.objects import DroppedObject, VisionObject
from vision.threshold import BgrImage

WHITE_BGR = (255, 255, 255)
CROSSHAIR_BGR = (0, 0, 0)
# The dropped ones in the objects view: a component filled light grey, a part split off
# one (a shadow, no label of its own) a grey box.
DROPPED_FILL_BGR = (215, 215, 215)
DROPPED_BOX_BGR = (150, 150, 150)


def crosshair_half_px(shape: tuple[int, ...]) -> int:
    """Half the crosshair's arm length: 1/80 of the image's diagonal, at least 4 px.

    >>> crosshair_half_px((480, 640))
    10
    """
    return max(4, round(float(np.hypot(shape[0], shape[1])) / 80))


def objects_image(
    labels: LabelImage,
    objects: Sequence[VisionObject],
    n_labels: int,
    crosshairs: bool = True,
    dropped: Sequence[DroppedObject] = (),
) -> BgrImage:
    """Each significant object in its colour on white (noise is background), with crosshairs.

    The `dropped` ones are drawn greyed under the objects: a labelled one filled
    light grey, a label-0 one (a part split off a component) as a grey box.

    >>> obj = VisionObject(1, 1, 2, (0.0, 0.5), (0, 0, 0, 1), (0, 0, 255))
    >>> objects_image(np.array([[1, 1, 2]], np.int32), [obj], 2, crosshairs=False)[0].tolist()
    [[0, 0, 255], [0, 0, 255], [255, 255, 255]]
    >>> shadow = DroppedObject(1, 2, 1, (0.0, 2.0), (0, 2, 0, 2), "shadow")
    >>> objects_image(np.array([[1, 1, 2]], np.int32), [obj], 2, False, [shadow])[0, 2].tolist()
    [215, 215, 215]
    """
    rows, cols = labels.shape
    filled = [d for d in dropped if d.label]
    painted = [(d.label, d.bbox_rc, DROPPED_FILL_BGR) for d in filled]
    painted += [(o.label, o.bbox_rc, o.color_bgr) for o in objects]
    boxes_px = sum((b[2] - b[0] + 1) * (b[3] - b[1] + 1) for _, b, _ in painted)
    if boxes_px <= rows * cols // 2:
        # Significant objects are few and small: paint each inside its own box,
        # one channel at a time (a scalar store is much faster than a 3-vector).
        image = np.full((rows, cols, 3), 255, np.uint8)
        for label, (r0, c0, r1, c1), color_bgr in painted:
            inside = labels[r0 : r1 + 1, c0 : c1 + 1] == label
            window = image[r0 : r1 + 1, c0 : c1 + 1]
            for channel, value in enumerate(color_bgr):
                window[:, :, channel][inside] = value
    else:
        # Large objects: one 32-bit lookup per pixel (B, G, R, pad) over the
        # whole frame, then cvtColor drops the pad byte.
        lut = np.full((n_labels + 1, 4), 255, np.uint8)
        for label, _, color_bgr in painted:
            lut[label, :3] = color_bgr
        bgra = np.take(lut.view(np.uint32).ravel(), labels).view(np.uint8).reshape(
            labels.shape + (4,)
        )
        image = u8(cv2.cvtColor(bgra, cv2.COLOR_BGRA2BGR))
    for d in dropped:
        if not d.label:
            r0, c0, r1, c1 = d.bbox_rc
            cv2.rectangle(image, (c0, r0), (c1, r1), DROPPED_BOX_BGR, 1)
    if crosshairs:
        draw_crosshairs(image, objects)
    return image


def draw_crosshairs(
    image: BgrImage, objects: Sequence[VisionObject], color_bgr: tuple[int, int, int] = CROSSHAIR_BGR
) -> BgrImage:
    """Draw a + over each centroid, in place (manual lab 6.4.1 step 4); returns the image."""
    half = crosshair_half_px(image.shape)
    for obj in objects:
        r, c = round(obj.centroid_rc[0]), round(obj.centroid_rc[1])
        # OpenCV's drawing takes points as (x, y) = (col, row).
        cv2.line(image, (c - half, r), (c + half, r), color_bgr, 1)
        cv2.line(image, (c, r - half), (c, r + half), color_bgr, 1)
    return image


def annotate(color_bgr: BgrImage, objects: Sequence[VisionObject]) -> BgrImage:
    """A copy of the camera frame with each object's box (in its colour), crosshair and id."""
    image = np.array(color_bgr, copy=True)
    if image.ndim == 2:
        image = u8(cv2.cvtColor(image, cv2.COLOR_GRAY2BGR))
    scale = max(0.35, image.shape[0] / 1200)
    for obj in objects:
        r0, c0, r1, c1 = obj.bbox_rc
        cv2.rectangle(image, (c0, r0), (c1, r1), obj.color_bgr, 1)
        cv2.putText(
            image, str(obj.id), (c0, max(r0 - 3, 10)), cv2.FONT_HERSHEY_SIMPLEX, scale,
            obj.color_bgr, 1, cv2.LINE_AA,
        )
    draw_crosshairs(image, objects, (0, 0, 255))
    return image
