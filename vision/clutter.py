"""What real lab tables add to the synthetic camera's picture: shadow, cable, uneven light, glare, JPEG.

Each painter works on world coordinates under the pixels (vision.projection),
so it draws through a tilted or distorted lens as the rest of the scene does.
None of them moves a block's pixels: the shadow and the light multiply the
colour that is there (the same chromaticity, darker), the glare recolours
pixels inside a block, and the cable lies on the table under the blocks.

>>> from vision.camera_model import CameraModel
>>> gain = spot_gain(CameraModel(), Spotlight((0.0, 0.0), 0.5))
>>> float(gain[0, 0]), round(float(gain[-1, -1]), 2)
(1.0, 0.5)
"""

from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray

from vision.camera_model import CameraModel
from vision.projection import Projection, pixel_world_cm
from vision.scene import ArmShadow, Block, Cable, Spotlight

# Specular glare saturates the sensor: near white whatever the lamp's spot or the block's colour.
GLARE_BGR = (250, 251, 252)
GLARE_WIDTH_CM = 0.25  # 3-4 px at the lab's 11-14 px/cm
GLARE_ANGLE_DEG = 30.0  # the streak's turn from the block's edge
GLARE_OFFSET_CM = 0.8  # from the block's centre: the streak misses the peg
CABLE_SAMPLES = 32  # segments of the drawn curve


def spot_gain(camera: CameraModel, spot: Spotlight) -> NDArray[np.float64]:
    """The lamp's spot per pixel: 1.0 at its centre, `corner_gain` at the farthest image corner."""
    rows, cols = camera.rows_px, camera.cols_px
    r0, c0 = spot.center_frac[0] * (rows - 1), spot.center_frac[1] * (cols - 1)
    far2 = max((r - r0) ** 2 + (c - c0) ** 2 for r in (0, rows - 1) for c in (0, cols - 1)) or 1.0
    d2 = (np.arange(rows)[:, None] - r0) ** 2 + (np.arange(cols)[None, :] - c0) ** 2
    return 1.0 - (1.0 - spot.corner_gain) * d2 / far2


def _box_window(view: Projection, xs, ys, margin_cm: float):
    """The image slices that can hold every world point within `margin_cm` of the points (xs, ys)."""
    xs, ys = np.asarray(xs, np.float64), np.asarray(ys, np.float64)
    corners_x = np.concatenate([xs + dx for dx in (-margin_cm, margin_cm) for _ in (0, 1)])
    corners_y = np.concatenate([ys + dy for _ in (0, 1) for dy in (-margin_cm, margin_cm)])
    rows, cols = view.world_to_image(corners_x, corners_y)
    if not (np.isfinite(rows).all() and np.isfinite(cols).all()):
        return slice(0, view.rows_px), slice(0, view.cols_px)  # a lens seeing the horizon: look everywhere
    r0, r1 = max(0, int(rows.min()) - 2), min(view.rows_px, int(rows.max()) + 3)
    c0, c1 = max(0, int(cols.min()) - 2), min(view.cols_px, int(cols.max()) + 3)
    if r0 >= r1 or c0 >= c1:
        return None
    return slice(r0, r1), slice(c0, c1)


def _segment_distance_cm(x, y, a, b):
    """Distance of points (x, y) to the segment from a to b (world cm)."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    length2 = dx * dx + dy * dy
    px, py = x - ax, y - ay
    t = np.clip((px * dx + py * dy) / length2, 0.0, 1.0) if length2 else 0.0
    return np.hypot(px - t * dx, py - t * dy)


def cable_points_cm(cable: Cable, samples: int = CABLE_SAMPLES) -> NDArray[np.float64]:
    """Points (x, y) along the cable's curve, from its start to its end.

    >>> cable_points_cm(Cable((0.0, 0.0), (1.0, 1.0), (2.0, 0.0)), 2).tolist()
    [[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]]
    """
    t = np.linspace(0.0, 1.0, samples + 1)[:, None]
    p0, p1, p2 = (np.asarray(p, np.float64) for p in (cable.start_xy_cm, cable.bend_xy_cm, cable.end_xy_cm))
    return (1 - t) ** 2 * p0 + 2 * (1 - t) * t * p1 + t * t * p2


def paint_cable(image, view: Projection, cable: Cable) -> None:
    """Paint the cable (unlit colour: the lighting is applied to the whole layer after)."""
    points = cable_points_cm(cable)
    half = cable.width_cm / 2
    win = _box_window(view, points[:, 0], points[:, 1], half)
    if win is None:
        return
    x, y = pixel_world_cm(view)
    wx, wy = x[win], y[win]
    distance = np.full(wx.shape, np.inf)
    for a, b in zip(points[:-1], points[1:], strict=True):
        np.minimum(distance, _segment_distance_cm(wx, wy, a, b), out=distance)
    image[win][distance <= half] = cable.color_bgr


@lru_cache(maxsize=8)
def shadow_gain(view: Projection, shadow: ArmShadow):
    """(window, gain): the light left under the arm's shadow, per pixel of a window (cached).

    The gain is `shadow.gain` inside the band and rises linearly to 1 across
    the soft edge; the shadow moves with the arm, so it is cached by position.
    """
    ox, oy = shadow.offset_xy_cm
    a = (shadow.from_xy_cm[0] + ox, shadow.from_xy_cm[1] + oy)
    b = (shadow.to_xy_cm[0] + ox, shadow.to_xy_cm[1] + oy)
    reach = shadow.width_cm / 2 + shadow.soft_cm / 2
    win = _box_window(view, [a[0], b[0]], [a[1], b[1]], reach)
    if win is None:
        return None, None
    x, y = pixel_world_cm(view)
    distance = _segment_distance_cm(x[win], y[win], a, b)
    soft = max(shadow.soft_cm, 1e-6)
    inside = np.clip((reach - distance) / soft, 0.0, 1.0)
    gain = (1.0 - (1.0 - shadow.gain) * inside)[:, :, None].astype(np.float32)  # <= 1.2 MB at 640x480
    gain.setflags(write=False)
    return win, gain


def apply_shadow(image, view: Projection, shadow: ArmShadow) -> None:
    """Dim what lies under the arm's shadow (in place): its colour times the gain."""
    win, gain = shadow_gain(view, shadow)
    if win is not None:
        image[win] = (image[win] * gain).astype(np.uint8)


def glare_inside(wx, wy, block: Block):
    """Which points (offsets wx, wy from the block's centre, world cm) are under its glare streak.

    A straight streak across the whole top, so a grey threshold sees the block
    in two; it leaves the peg alone (the peg is matte wood).
    """
    a = math.radians(block.yaw_deg)
    u = math.cos(a) * wx + math.sin(a) * wy
    v = -math.sin(a) * wx + math.cos(a) * wy
    half = block.size_cm / 2
    g = math.radians(GLARE_ANGLE_DEG)
    across = -math.sin(g) * u + math.cos(g) * v - GLARE_OFFSET_CM
    inside = (np.abs(u) <= half) & (np.abs(v) <= half) & (np.abs(across) <= GLARE_WIDTH_CM / 2)
    if block.peg:
        inside &= np.hypot(u, v) > block.peg_diameter_cm / 2
    return inside


def jpeg_round_trip(image, quality: int):
    """The frame as a camera that sends JPEG gives it: encoded at `quality` (1-100) and decoded.

    >>> frame = np.full((8, 8, 3), 100, np.uint8)
    >>> jpeg_round_trip(frame, 90).shape
    (8, 8, 3)
    """
    ok, encoded = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:  # OpenCV encodes any 8-bit BGR image; keep the frame rather than lose it
        return image
    return cv2.imdecode(encoded, cv2.IMREAD_COLOR)
