"""The object mask of each mode: the lab's global Otsu, adaptive, background difference; colour on top.

When each works (docs/vision-modes.md has the long form):

- otsu (the default, the manual's lab 5.4.1): one grey threshold for the whole
  searched area. Blocks darker than an evenly lit, light board.
- adaptive: a pixel is an object when it is darker than the mean of the window
  around it. Uneven light (a lamp on one side), where one threshold puts the
  dim side of the table with the objects.
- background: a pixel is an object when it differs from a learned frame of the
  empty table. Any colour of block, light or dark; the pegboard's holes are in
  the empty frame too, so they are gone. Needs the camera and the light as
  they were when the background was learned.
- colour (`color_mode`, with any of the three): also the pixels whose chroma is
  far from the board's: light-coloured blocks that a grey threshold loses.

>>> from vision.threshold import gray_histogram
>>> img = np.full((20, 30, 3), 230, np.uint8); img[5:10, 5:10] = 30
>>> gray = img[:, :, 0]
>>> threshold, mask = object_mask_for(VisionParams(), img, gray, gray_histogram(gray), (0, 0))
>>> threshold, int(mask.sum())
(129, 25)
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vision.background import difference_mask
from vision.color_mode import chroma_mask
from vision.params import VisionParams
from vision.threshold import (
    BgrImage,
    GrayImage,
    ObjectMask,
    adaptive_mask,
    object_mask,
    otsu_threshold,
)


def object_mask_for(
    params: VisionParams,
    color_roi: BgrImage,
    gray_roi: GrayImage,
    hist: NDArray[np.int64],
    offset_rc: tuple[int, int],
    chroma: tuple[GrayImage, GrayImage, tuple[int, int]] | None = None,
) -> tuple[int | None, ObjectMask]:
    """(grey threshold or None, object mask) of the searched area in the params' mode.

    The threshold is the global one (Otsu's, or fixed by hand) in the otsu mode,
    None in the others (their mask is not one grey level's split).
    `offset_rc` is the area's top-left corner in the frame (for the background);
    `chroma`, the area's Cr and Cb planes (vision.color_mode.luma_chroma) and the board's
    chroma (board_chroma) for colour mode.
    """
    threshold: int | None = None
    if params.threshold_mode == "adaptive":
        mask = adaptive_mask(gray_roi)
    elif params.threshold_mode == "background":
        assert params.background is not None and params.background.image_bgr is not None
        r0, c0 = offset_rc
        rows, cols = gray_roi.shape
        mask = difference_mask(color_roi, params.background.image_bgr[r0 : r0 + rows, c0 : c0 + cols])
    else:
        threshold = params.fixed_threshold if params.fixed_threshold is not None else otsu_threshold(hist)
        mask = object_mask(gray_roi, threshold)
    if params.color_mode and chroma is not None:
        cr, cb, board = chroma
        coloured = chroma_mask(cr, cb, params.min_chroma_distance, board)
        mask = np.bitwise_or(mask, coloured, out=coloured)
    return threshold, mask
