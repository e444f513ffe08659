"""Colour-aware object finding: light-coloured blocks that a grey threshold loses.

A pale yellow or pink block on a white pegboard has almost the board's grey
value, so Otsu's split (objects dark, background light) puts it in the
background. Its hue still differs from the board's. This mode adds to the
grey threshold's objects every pixel whose chroma, the (Cr, Cb) of YCrCb
(red and blue minus the luma, which is the grey value), is far from the
board's: lightness is left out, so the lighting gradient across the table
and a shadow on a grey board do not count as colour. YCrCb rather than CIE
Lab because OpenCV converts to it in fixed point, several times faster, and
a live camera pays for it every frame.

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

# Distance (|dCr| + |dCb|, 8-bit YCrCb units) under which a pixel counts as board
# coloured: sensor noise of a few grey levels and the pegboard's dark holes stay
# under 6 after the 3x3 blur, a light pink block (about 22) and a pale yellow
# one (about 57) are well above it.
MIN_CHROMA_DISTANCE = 12.0


def chroma_distance(image_bgr: BgrImage) -> NDArray[np.uint8]:
    """Per-pixel |dCr| + |dCb| from the board's chroma (the median pixel's), blurred 3x3.

    >>> img = np.full((8, 8, 3), 240, np.uint8); img[:3, :3] = (150, 235, 250)  # pale yellow
    >>> d = chroma_distance(img); bool(d[1, 1] > 20), int(d[7, 7])
    (True, 0)
    """
    ycc = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2YCrCb)
    # The board fills most of the view, so its chroma is the median; a
    # strided sample is enough and much cheaper than the full frame.
    step = max(1, int(np.sqrt(image_bgr.shape[0] * image_bgr.shape[1] / 5000)))
    sample = ycc[::step, ::step].reshape(-1, 3)
    cr0, cb0 = (float(v) for v in np.median(sample[:, 1:], axis=0))
    _, d_cr, d_cb = cv2.split(cv2.absdiff(ycc, (0.0, cr0, cb0, 0.0)))
    return cv2.blur(cv2.add(d_cr, d_cb), (3, 3))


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
