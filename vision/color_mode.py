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

from vision.cv_types import u8
from vision.threshold import BgrImage, GrayImage, ObjectMask, channel_medians

# Distance (|dCr| + |dCb|, 8-bit YCrCb units) under which a pixel counts as board
# coloured: sensor noise of a few grey levels and the pegboard's dark holes stay
# under 6 after the 3x3 median, a light pink block (about 22) and a pale yellow
# one (about 57) are well above it.
MIN_CHROMA_DISTANCE = 12.0


def luma_chroma(image_bgr: BgrImage) -> tuple[GrayImage, GrayImage, GrayImage]:
    """The Y (luma), Cr and Cb planes of a BGR image, from one fixed-point conversion.

    Y has the grayscale's weights (0.299 R + 0.587 G + 0.114 B), rounded in
    OpenCV's fixed point: within one grey level of `to_grayscale`, so colour mode
    takes it as its grey image and pays for one conversion, not two.

    >>> y, cr, cb = luma_chroma(np.array([[[255, 0, 0], [128, 128, 128]]], np.uint8))  # blue; grey
    >>> y.tolist(), cr.tolist(), cb.tolist()
    ([[29, 128]], [[107, 128]], [[255, 128]])
    """
    y, cr, cb = cv2.split(cv2.cvtColor(image_bgr, cv2.COLOR_BGR2YCrCb))
    return u8(y), u8(cr), u8(cb)


def board_chroma(cr: GrayImage, cb: GrayImage) -> tuple[int, int]:
    """The board's (Cr, Cb): the board fills most of the view, so the median (of a strided sample).

    >>> board_chroma(np.full((4, 4), 130, np.uint8), np.full((4, 4), 120, np.uint8))
    (130, 120)
    """
    (cr0,) = channel_medians(cr[:, :, None], (0,))
    (cb0,) = channel_medians(cb[:, :, None], (0,))
    return cr0, cb0


def board_bgr(luma: int, chroma: tuple[int, int]) -> tuple[int, int, int]:
    """The BGR colour of a (Y, Cr, Cb): the board's colour from its luma and chroma medians.

    >>> board_bgr(240, (128, 128))
    (240, 240, 240)
    """
    pixel = np.array([[[luma, chroma[0], chroma[1]]]], np.uint8)
    b, g, r = cv2.cvtColor(pixel, cv2.COLOR_YCrCb2BGR)[0, 0]
    return int(b), int(g), int(r)


def chroma_distance_planes(cr: GrayImage, cb: GrayImage,
                           reference: tuple[int, int] | None = None) -> NDArray[np.uint8]:
    """Per-pixel |dCr| + |dCb| from the board's chroma (`reference`, or board_chroma), 3x3 median filtered.

    >>> img = np.full((8, 8, 3), 240, np.uint8); img[:3, :3] = (150, 235, 250)  # pale yellow
    >>> d = chroma_distance_planes(*luma_chroma(img)[1:]); bool(d[1, 1] > 20), int(d[7, 7])
    (True, 0)
    """
    cr0, cb0 = reference if reference is not None else board_chroma(cr, cb)
    # Two buffers for the five steps: a live camera pays for every new frame-sized array.
    distance = u8(cv2.absdiff(cr, cr0))  # type: ignore[call-overload]  # OpenCV takes a scalar src2; its stubs name arrays only
    other = u8(cv2.absdiff(cb, cb0))  # type: ignore[call-overload]  # the same scalar src2
    cv2.add(distance, other, dst=distance)
    # A median, not a mean: it quiets the sensor noise without spreading a saturated
    # block's colour onto the board around it (a mean grows every such block by a pixel).
    return u8(cv2.medianBlur(distance, 3, dst=other))


def chroma_mask(cr: GrayImage, cb: GrayImage, min_distance: float = MIN_CHROMA_DISTANCE,
                reference: tuple[int, int] | None = None) -> ObjectMask:
    """True where the chroma (the Cr, Cb planes of `luma_chroma`) is farther than min_distance
    from the board's.

    A fixed distance, not Otsu's split of the distances: with saturated and
    pale blocks in view, Otsu separates the two kinds of colour and loses the
    pale blocks again.
    """
    distance = chroma_distance_planes(cr, cb, reference)
    # 1 where farther (bytes 0 and 1: a boolean mask as it is), in the distance's own buffer.
    return cv2.threshold(distance, min_distance, 1, cv2.THRESH_BINARY, dst=distance)[1].view(np.bool_)
