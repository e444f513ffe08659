"""Grayscale, histogram and Otsu's threshold (manual lab 5.4.1, SH&V 11.3).

Objects are dark, the background light: a pixel with grey value z is part of
an object when z <= z_t. The thresholded image is drawn as the manual does,
objects black (0) and background white (255).
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from vision.cv_types import u8
from vision.errors import VisionError

GrayImage = NDArray[np.uint8]
"""(rows, cols) uint8, 0 = black, 255 = white."""
BgrImage = NDArray[np.uint8]
"""(rows, cols, 3) uint8 in OpenCV's blue, green, red order."""
ObjectMask = NDArray[np.bool_]
"""(rows, cols) bool, True where the pixel belongs to an object."""

# Relative tolerance under which two between-class variances count as equal
# (the curve is flat across an empty gap of the histogram, up to round-off).
_TIE_RTOL = 1e-9
_LEVELS = np.arange(256, dtype=np.float64)


def check_image(image: np.ndarray, what: str = "image") -> None:
    """Refuse what the pipeline cannot work on, with a message saying why.

    >>> check_image(np.zeros((0, 4), np.uint8))
    Traceback (most recent call last):
    ...
    vision.errors.VisionError: image is empty (0x4 pixels)
    """
    if not isinstance(image, np.ndarray):
        raise VisionError(f"{what} is not an image array (got {type(image).__name__})")
    if image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] not in (1, 3, 4)):
        raise VisionError(f"{what} has shape {image.shape}; expected rows x cols (x 1, 3 or 4)")
    if image.shape[0] == 0 or image.shape[1] == 0:
        raise VisionError(f"{what} is empty ({image.shape[0]}x{image.shape[1]} pixels)")
    if image.dtype != np.uint8:
        raise VisionError(f"{what} has pixel type {image.dtype}; expected uint8")


def to_grayscale(image: np.ndarray) -> GrayImage:
    """Grey values with OpenCV's weights (0.299 R + 0.587 G + 0.114 B); a grey image passes.

    >>> to_grayscale(np.array([[[255, 0, 0]]], np.uint8))  # pure blue
    array([[29]], dtype=uint8)
    """
    check_image(image)
    if image.ndim == 2:
        return image
    if image.shape[2] == 1:
        return image[:, :, 0]
    code = cv2.COLOR_BGRA2GRAY if image.shape[2] == 4 else cv2.COLOR_BGR2GRAY
    return u8(cv2.cvtColor(image, code))


def gray_histogram(gray: GrayImage) -> NDArray[np.int64]:
    """H[z] = how many pixels have grey value z, for z in 0..255 (manual 5.4.1 step 4).

    >>> gray_histogram(np.array([[0, 0, 7]], np.uint8))[[0, 7]]
    array([2, 1])
    """
    check_image(gray, "grey image")
    # calcHist is several times faster than np.bincount on a full frame, and
    # faster still on the pixels as one long row.
    hist = cv2.calcHist([np.ascontiguousarray(gray).reshape(1, -1)], [0], None, [256], [0, 256])
    return hist.ravel().astype(np.int64)


def channel_medians(image: np.ndarray, channels: tuple[int, ...], samples: int = 2000) -> tuple[int, ...]:
    """The median of each chosen channel of a uint8 image, over a strided sample of about `samples` pixels.

    From each channel's histogram (a bincount of the sample, no sort): the level
    where the running count first reaches half. What covers most of a view (the
    board under the blocks) is its median.

    >>> img = np.full((50, 50, 3), 240, np.uint8); img[:10, :10] = (20, 30, 40)
    >>> channel_medians(img, (0, 2))
    (240, 240)
    """
    step = max(1, int(np.sqrt(image.shape[0] * image.shape[1] / samples)))
    sample = image[::step, ::step]
    return tuple(histogram_quantile(np.bincount(sample[:, :, channel].ravel(), minlength=256), 0.5)
                 for channel in channels)


def histogram_quantile(hist: NDArray[np.integer], fraction: float) -> int:
    """The lowest level at or below which `fraction` of a histogram's counts lie (0.5: the median).

    >>> histogram_quantile(np.bincount([3, 3, 7, 9], minlength=256), 0.5)
    3
    >>> histogram_quantile(np.bincount([3, 3, 7, 9], minlength=256), 0.99)
    9
    """
    cumulative = np.cumsum(hist)
    return int(np.searchsorted(cumulative, fraction * float(cumulative[-1])))


def between_class_variance(hist: NDArray[np.integer]) -> NDArray[np.float64]:
    """sigma_B^2(z) for every candidate threshold z; NaN where q0(z) is 0 or 1.

    The book's recursion, q0(z+1) = q0(z) + P(z+1) and
    mu0(z+1) = (q0 mu0 + (z+1) P(z+1)) / q0(z+1), is a running sum, so it is
    computed with cumulative sums. Minimising the within-group variance
    sigma_W^2 = sigma^2 - sigma_B^2 is maximising
    sigma_B^2 = q0 (1 - q0) (mu0 - mu1)^2. Where q0 is 0 (nothing at or below
    z) or 1 (nothing above) one group is empty: no split, and no division.

    >>> v = between_class_variance(np.array([1, 0, 1] + [0] * 253))
    >>> float(v[0]), float(v[1]), bool(np.isnan(v[2]))
    (1.0, 1.0, True)
    """
    var_b, valid = _between_class(hist)
    var_b[~valid] = np.nan
    return var_b


def _between_class(hist: NDArray[np.integer]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """sigma_B^2 (0 where there is no split) and where a split exists."""
    hist = np.asarray(hist, dtype=np.float64)
    if hist.shape != (256,) or hist.min() < 0:
        raise VisionError("a histogram has 256 non-negative counts")
    # Pixel counts, not probabilities, decide where a group is empty: they
    # are exact, where q0 = 1 - 1e-17 would pass for a split.
    count0 = np.cumsum(hist)
    total = count0[-1]
    count1 = total - count0
    valid = (count0 > 0) & (count1 > 0)
    m0 = np.cumsum(_LEVELS * hist)  # N q0 mu0
    # q0 q1 (mu0 - mu1)^2 with mu0 = m0 / count0, mu1 = (M - m0) / count1 is
    # (N m0 - M count0)^2 / (N^2 count0 count1): one division, done only
    # where both groups have pixels.
    num = (total * m0 - m0[-1] * count0) ** 2
    var_b = np.divide(num, (total * total) * count0 * count1, out=np.zeros(256), where=valid)
    return var_b, valid


def otsu_threshold(hist: NDArray[np.integer]) -> int | None:
    """The grey level z_t that best splits the histogram; None when it cannot be split.

    None means fewer than two grey values occur (a blank or single-valued
    image): there is no background/object split to find.

    Every z in an empty gap of the histogram gives the same split, so the
    maximum is often a plateau. OpenCV returns its lowest z; here the middle
    of the plateau is returned, which splits this image identically and is
    the most robust choice for the next frame, whose values wander a little.

    >>> hist = np.zeros(256, np.int64); hist[[20, 200]] = [30, 70]
    >>> otsu_threshold(hist)  # any of 20..199 splits alike; the middle
    109
    >>> hist[20] = 0; print(otsu_threshold(hist))
    None
    """
    var_b, valid = _between_class(hist)
    if not valid.any():
        return None
    # Where both groups have pixels their means differ, so sigma_B^2 > 0 and
    # the 0 left where there is no split never comes near the maximum.
    near = var_b >= var_b.max() * (1.0 - _TIE_RTOL)
    first = int(np.argmax(near))
    after = np.flatnonzero(~near[first:])
    last = first + (int(after[0]) - 1 if after.size else 255 - first)
    return (first + last) // 2


def object_mask(gray: GrayImage, threshold: int | None) -> ObjectMask:
    """True where z <= threshold (an object); all False when the threshold is None.

    >>> object_mask(np.array([[10, 128, 129]], np.uint8), 128)
    array([[ True,  True, False]])
    """
    if threshold is None:
        return np.zeros(gray.shape, np.bool_)
    return gray <= threshold


def as_mask(marked: NDArray[np.uint8]) -> ObjectMask:
    """An OpenCV 0/255 image as a boolean mask (bytes 0 and 1: `~` and `sum` stay right).

    >>> as_mask(np.array([[0, 255]], np.uint8))
    array([[False,  True]])
    """
    return cv2.min(marked, 1).view(np.bool_)


def binarize(mask: ObjectMask) -> GrayImage:
    """The manual's thresholded image: objects black (0), background white (255).

    >>> binarize(np.array([[True, False]]))
    array([[  0, 255]], dtype=uint8)
    """
    # cv2.compare writes 255 where the mask is 0 (background) in one SIMD pass.
    return u8(cv2.compare(mask.view(np.uint8), 0, cv2.CMP_EQ))  # type: ignore[call-overload]  # OpenCV takes a scalar src2; its stubs name arrays only


# The local threshold: a pixel is an object when it is this many grey levels darker
# than the mean of the window around it. Sensor noise (a few levels) stays under it.
ADAPTIVE_OFFSET_LEVELS = 12
# The window is this fraction of the image's width (odd, at least 3 px): several
# blocks wide, so a block's inside is darker than its window's mean, yet small
# enough that the light does not change much across it.
ADAPTIVE_WINDOW_FRACTION = 1 / 4


def adaptive_window_px(cols: int) -> int:
    """The local threshold's window side for an image `cols` wide (odd).

    >>> adaptive_window_px(640), adaptive_window_px(10)
    (161, 3)
    """
    side = max(3, int(cols * ADAPTIVE_WINDOW_FRACTION))
    return side if side % 2 else side + 1


def adaptive_mask(gray: GrayImage, window_px: int | None = None,
                  offset_levels: int = ADAPTIVE_OFFSET_LEVELS) -> ObjectMask:
    """True where a pixel is `offset_levels` darker than its window's mean (a local threshold).

    For uneven light: the lab's one global threshold puts the dim side of the
    table with the objects, or the lit side's dark blocks with the background.

    >>> img = np.tile(np.linspace(250, 120, 40).astype(np.uint8), (20, 1))  # light fading left to right
    >>> img[5:10, 30:35] = 60; img[5:10, 3:8] = 200  # a dark block in the dim part, a grey one in the lit
    >>> m = adaptive_mask(img, 15); bool(m[7, 32]), bool(m[7, 5]), int(m.sum())
    (True, True, 50)
    """
    check_image(gray, "grey image")
    side = adaptive_window_px(gray.shape[1]) if window_px is None else int(window_px)
    if side < 3 or side % 2 == 0:
        raise VisionError(f"the local threshold's window is an odd number of pixels >= 3, not {side}")
    objects = cv2.adaptiveThreshold(gray, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV,
                                    side, offset_levels)
    return as_mask(u8(objects))
