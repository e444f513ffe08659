"""Where the camera sees a placed block (lab 6.4.3): the object nearest a place's target, in world cm.

A place is checked, not assumed (issue 26): after the arm lets go, the frame is
labelled (`vision.pipeline.analyze`), each object's centroid goes through the
calibration's pixel -> world map (on the block-top plane), and the centroid
nearest the target, within `within_cm`, is where the block stands; None when
no object is seen that near. Pure: a frame and a map in, a point out.

Worked example: a 40 x 60 px frame, one dark 10 x 10 px block on a light table,
a map of 2 px per cm (world x = col / 2, y = row / 2). The block's centroid is
pixel (14.5, 24.5), world (12.25, 7.25) cm:

>>> import numpy as np
>>> frame = np.full((40, 60, 3), 230, np.uint8); frame[10:20, 20:30] = 30
>>> to_world = lambda row, col: (col / 2, row / 2)
>>> block_seen_near(frame, to_world, (12.0, 7.0), within_cm=3.8)
(12.25, 7.25)
>>> block_seen_near(frame, to_world, (25.0, 7.0), within_cm=3.8) is None
True
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import numpy as np

from vision.pipeline import VisionParams, analyze

Point = tuple[float, float]


def nearest_seen(points_world_cm: Iterable[Point], target_xy_cm: Point, within_cm: float) -> Point | None:
    """The point nearest the target no further than `within_cm` from it, or None.

    >>> nearest_seen([(10.0, 0.0), (31.0, 4.0), (34.4, 4.1)], (34.0, 4.0), 3.8)
    (34.4, 4.1)
    >>> nearest_seen([(10.0, 0.0)], (34.0, 4.0), 3.8) is None
    True
    """
    near = [(math.dist(p, target_xy_cm), (float(p[0]), float(p[1]))) for p in points_world_cm]
    near = [n for n in near if n[0] <= within_cm]
    return min(near)[1] if near else None


def block_seen_near(image_bgr: np.ndarray, to_world: Callable[[float, float], Point], target_xy_cm: Point,
                    within_cm: float, params: VisionParams | None = None) -> Point | None:
    """Label the frame; the world centroid of the object nearest the target within `within_cm`, or None.

    `to_world(row, col)` is the calibration's pixel -> world map (cm, on the block-top plane).
    """
    result = analyze(image_bgr, params)
    return nearest_seen((to_world(*o.centroid_rc) for o in result.objects), target_xy_cm, within_cm)


__all__ = ["block_seen_near", "nearest_seen"]
