"""The empty table: a background model for shadow rejection and background difference.

A camera over a lab table sees more dark things than blocks: the arm's
shadow, the pegboard's holes, a cable. Two of those the empty table
explains. A shadow is the table's own colour, darker: same chromaticity,
lower brightness. The holes are in a frame of the empty table too, so a
frame minus that frame no longer has them.

The model is either a captured frame of the empty table ("learn background",
`Background.from_frame`), or, where none was captured, the searched area's
dominant colour (`Background.dominant`), one colour for every pixel.

>>> empty = np.full((4, 6, 3), (200, 210, 220), np.uint8)
>>> bg = Background.from_frame(empty)
>>> bg.shape, bg.learned
((4, 6), True)
>>> Background.dominant(empty).color_bgr
(200, 210, 220)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from vision.cv_types import f32, u8
from vision.errors import VisionError
from vision.threshold import BgrImage, as_mask, channel_medians, check_image

FILE_NAME = "background.png"
"""The learned background, beside the calibration in the user's config folder."""


@dataclass(frozen=True, eq=False)
class Background:
    """What the table looks like with nothing on it.

    `image_bgr` is a read-only frame of the empty table (`learned`), or None
    when only `color_bgr`, the dominant colour, is known.
    """

    color_bgr: tuple[int, int, int]
    image_bgr: BgrImage | None = field(default=None, repr=False)

    @classmethod
    def from_frame(cls, frame: np.ndarray) -> Background:
        """The background learned from a frame of the empty table (a colour or grey frame)."""
        check_image(frame, "background frame")
        image = _as_bgr(frame).copy()
        image.setflags(write=False)
        return cls(dominant_color(image), image)

    @classmethod
    def dominant(cls, frame: np.ndarray) -> Background:
        """A one-colour background: the frame's dominant colour (its per-channel median)."""
        check_image(frame, "frame")
        return cls(dominant_color(_as_bgr(frame)))

    @property
    def learned(self) -> bool:
        """Whether this is a captured frame of the empty table (not just a colour)."""
        return self.image_bgr is not None

    @property
    def shape(self) -> tuple[int, int] | None:
        """(rows, cols) of the learned frame; None for a one-colour background."""
        return None if self.image_bgr is None else self.image_bgr.shape[:2]

    def check_fits(self, shape: tuple[int, ...], what: str = "the background") -> None:
        """Refuse a learned background of another size than the frame (VisionError saying both).

        >>> Background.from_frame(np.zeros((4, 6, 3), np.uint8)).check_fits((480, 640))
        Traceback (most recent call last):
        ...
        vision.errors.VisionError: the background is 6x4 pixels, the frame 640x480: learn the background again at this camera's size
        """
        if self.image_bgr is None:
            return
        rows, cols = self.image_bgr.shape[:2]
        if (rows, cols) != tuple(shape[:2]):
            raise VisionError(
                f"{what} is {cols}x{rows} pixels, the frame {shape[1]}x{shape[0]}: "
                "learn the background again at this camera's size"
            )


def _as_bgr(frame: np.ndarray) -> BgrImage:
    if frame.ndim == 2:
        return u8(cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR))
    if frame.shape[2] == 1:
        return u8(cv2.cvtColor(frame[:, :, 0], cv2.COLOR_GRAY2BGR))
    if frame.shape[2] == 4:
        return u8(cv2.cvtColor(frame, cv2.COLOR_BGRA2BGR))
    return frame


def dominant_color(image_bgr: BgrImage) -> tuple[int, int, int]:
    """The per-channel median (vision.threshold.channel_medians): the colour that covers most of the view.

    >>> img = np.full((50, 50, 3), 240, np.uint8); img[:10, :10] = (20, 30, 40)
    >>> dominant_color(img)
    (240, 240, 240)
    """
    b, g, r = channel_medians(image_bgr, (0, 1, 2))
    return b, g, r


def default_background_path() -> Path:
    """Where the app keeps the learned background: the user's config folder, beside the calibration."""
    from vision.calibration.file import default_calibration_path

    return default_calibration_path().with_name(FILE_NAME)


def save_background(background: Background, path: str | Path) -> None:
    """Write the learned frame as a PNG, atomically (a failed write leaves any old file whole)."""
    from rhino.files import save_bytes_file

    if background.image_bgr is None:
        raise VisionError("only a learned background (a frame of the empty table) can be saved")
    ok, data = cv2.imencode(".png", background.image_bgr)
    if not ok:  # pragma: no cover - PNG encoding of a uint8 frame does not fail
        raise VisionError(f"{path}: cannot encode the background as PNG")
    save_bytes_file(path, data.tobytes(), "the background", VisionError)


def load_background(path: str | Path) -> Background:
    """A learned background from an image file of the empty table (VisionError if unreadable,
    or smaller than any frame the pipeline analyses)."""
    from vision.image_header import check_image_side
    from vision.sources import load_image

    image = load_image(path)
    rows_px, cols_px = image.shape[:2]
    check_image_side(rows_px, cols_px, str(path))
    return Background.from_frame(image)


# A pixel differs from the empty table when some channel is off by more than a tenth of
# the empty table's level there, and by at least this many levels: sensor noise of a few
# levels on both frames stays under it, and a light pink block on a white board (about
# 38 levels off in full light, 21 where the lamp leaves half the light) is above it.
DIFFERENCE_FRACTION = 0.1
DIFFERENCE_LEVELS = 12
# A shadow keeps the table's chromaticity, (b, g, r) / (b + g + r), within this...
SHADOW_MAX_CHROMA = 0.03
# ...and its brightness, over the table's, in this range: darker than the table (a
# tenth less is not yet in the dark class) and not as dark as a black block (about
# 0.2 of a white board, 0.25 with its peg and edges), which a shadow under a lamp with
# the room's light around it never is.
SHADOW_RATIO_RANGE = (0.3, 0.9)
# Against a learned frame a pixel as bright as the table there is the table itself (a
# shadow that was there when it was learned, a hole): up to this ratio, sensor noise on top.
LEARNED_RATIO_MAX = 1.1


def difference_mask(frame_bgr: BgrImage, empty_bgr: BgrImage) -> NDArray[np.bool_]:
    """True where the frame differs from the empty table's frame in some channel by more than
    DIFFERENCE_FRACTION of the table's level (DIFFERENCE_LEVELS at least): a dim corner's
    smaller differences count as much as a lit one's.

    >>> empty = np.full((3, 4, 3), 200, np.uint8); frame = empty.copy(); frame[1, 2] = (200, 150, 200)
    >>> difference_mask(frame, empty).astype(int).tolist()
    [[0, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 0]]
    """
    frame_bgr = _as_bgr(frame_bgr)
    if frame_bgr.shape != empty_bgr.shape:
        raise VisionError(f"the empty table's frame is {empty_bgr.shape[1]}x{empty_bgr.shape[0]} "
                          f"pixels, this one {frame_bgr.shape[1]}x{frame_bgr.shape[0]}")
    diff = cv2.absdiff(frame_bgr, empty_bgr)
    # (A bare scalar would be OpenCV's (v, 0, 0, 0): the floor for the blue channel only.)
    floor = (float(DIFFERENCE_LEVELS),) * 4
    limit = cv2.max(cv2.convertScaleAbs(empty_bgr, alpha=DIFFERENCE_FRACTION), floor)
    # Any channel over its limit: a single-channel max of the three comparisons.
    rows, cols = diff.shape[:2]
    over = cv2.compare(diff, limit, cv2.CMP_GT).reshape(rows, cols, 3)
    return as_mask(u8(cv2.max(cv2.max(over[:, :, 0], over[:, :, 1]), over[:, :, 2])))


def shadow_pixels(frame_bgr: BgrImage, table_bgr: np.ndarray | tuple[int, int, int]) -> NDArray[np.bool_]:
    """True where a pixel looks like the table in shadow: its chromaticity, darker.

    `table_bgr` is the empty table under these pixels: an image of the same
    size (a learned background's crop) or one colour. Against a learned image a
    pixel no brighter than the table there (LEARNED_RATIO_MAX) counts too: it is
    the table as it was learned, shadow and all.

    >>> table = (200, 210, 220)
    >>> px = np.array([[(100, 105, 110), (100, 40, 30), (40, 42, 44), (190, 200, 209)]], np.uint8)
    >>> shadow_pixels(px, table).tolist()  # half as bright; blue; a fifth; almost as bright
    [[True, False, False, False]]
    """
    # Without divisions: with S = b + g + r and T the table's sum, the ratio test is
    # low T <= S <= high T and the chromaticity test |c T - t S| <= tol S T per channel.
    channels = cv2.split(frame_bgr.astype(np.float32))
    if isinstance(table_bgr, np.ndarray) and table_bgr.ndim == 3:
        table: list[NDArray[np.float32]] | list[np.float32] = [
            f32(t) for t in cv2.split(table_bgr.astype(np.float32))]
    else:
        table = [np.float32(v) for v in table_bgr]
    s_frame = channels[0] + channels[1] + channels[2]
    s_table = np.maximum(table[0] + table[1] + table[2], np.float32(1.0))
    low, high = SHADOW_RATIO_RANGE
    if isinstance(table_bgr, np.ndarray) and table_bgr.ndim == 3:
        high = LEARNED_RATIO_MAX
    shadow = (s_frame >= low * s_table) & (s_frame <= high * s_table)
    tolerance = SHADOW_MAX_CHROMA * s_frame * s_table
    for c, t in zip(channels, table, strict=True):
        shadow &= np.abs(c * s_table - t * s_frame) <= tolerance
    return shadow
