"""Colour-aware object finding: light-coloured blocks that a grey threshold loses.

A pale yellow or pink block on a white pegboard has almost the board's grey
value, so Otsu's split (objects dark, background light) puts it in the
background. Its hue still differs from the board's. This mode adds to the
grey threshold's objects every pixel whose chroma, the (a, b) of CIE Lab,
is far from the board's: lightness is left out, so the lighting gradient
across the table does not count as colour.

When to use which:
- grayscale (the lab's method): blocks darker than the board; fastest, and
  the threshold is the manual's.
- colour (`--color`): some blocks are light but coloured. It cannot find a
  light block with no colour (white, light grey) on a white board; it can
  add coloured stickers or stains on the board, which noise elimination
  then has to remove.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from vision.threshold import BgrImage, ObjectMask

# Distance in OpenCV's 8-bit Lab units (a, b span 0..255) under which a pixel
# counts as board coloured: sensor noise of a few grey levels stays well below
# it after the 3x3 blur, a light pink block (about 19) above it.
MIN_CHROMA_DISTANCE = 12.0


def chroma_distance(image_bgr: BgrImage) -> NDArray[np.float32]:
    """Per-pixel distance of the (a, b) chroma from the board's (the median pixel's).

    >>> img = np.full((8, 8, 3), 240, np.uint8); img[:3, :3] = (150, 235, 250)  # pale yellow
    >>> d = chroma_distance(img); bool(d[1, 1] > 20), float(d[7, 7])
    (True, 0.0)
    """
    lab = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2Lab)
    a = lab[:, :, 1].astype(np.float32)
    b = lab[:, :, 2].astype(np.float32)
    # The board fills most of the view, so its chroma is the median; a
    # strided sample is enough and much cheaper than the full frame.
    step = max(1, int(np.sqrt(a.size / 20000)))
    a0 = float(np.median(a[::step, ::step]))
    b0 = float(np.median(b[::step, ::step]))
    a = cv2.blur(a - a0, (3, 3))
    b = cv2.blur(b - b0, (3, 3))
    return cv2.magnitude(a, b)


def chroma_mask(image_bgr: BgrImage, min_distance: float = MIN_CHROMA_DISTANCE) -> ObjectMask:
    """True where the chroma is farther than min_distance from the board's.

    A fixed distance, not Otsu's split of the distances: with saturated and
    pale blocks in view, Otsu separates the two kinds of colour and loses the
    pale blocks again.
    """
    return chroma_distance(image_bgr) > min_distance


def color_object_mask(
    image_bgr: BgrImage, gray_mask: ObjectMask, min_distance: float = MIN_CHROMA_DISTANCE
) -> ObjectMask:
    """The grey threshold's objects plus the pixels of distinct colour."""
    return gray_mask | chroma_mask(image_bgr, min_distance)
