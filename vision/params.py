"""How to process a frame: `VisionParams`, and the region of interest's checks.

Apart from the pipeline so that the mode's mask (vision.modes) and the pipeline
both read the parameters without importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from vision.background import Background
from vision.calibration.intrinsics import Intrinsics
from vision.color_mode import MIN_CHROMA_DISTANCE
from vision.errors import VisionError
from vision.labeling import ENGINES, Engine
from vision.objects import OBJECT_FILTERS, ObjectFilter

RoiRC = tuple[int, int, int, int]
"""(r0, c0, r1, c1), inclusive: rows r0..r1 and cols c0..c1."""

ThresholdMode = Literal["otsu", "adaptive", "background"]
"""How the object mask is made: the lab's global Otsu threshold, a local (adaptive)
threshold, or the difference from a learned frame of the empty table."""
THRESHOLD_MODES: tuple[ThresholdMode, ...] = ("otsu", "adaptive", "background")


@dataclass(frozen=True)
class VisionParams:
    """How to process a frame.

    - engine: "opencv" (cv2.connectedComponentsWithStats) or "numpy" (the lab's
      two-pass algorithm, vectorized); same objects either way.
    - min_area_px: noise threshold in pixels; None chooses it automatically.
    - roi_rc: only this (inclusive) rectangle is searched; None = the frame.
    - color_mode: also find light-coloured blocks (see vision.color_mode).
    - fixed_threshold: a grey threshold set by hand instead of Otsu's.
    - undistort: the camera's intrinsics: frames are undistorted before anything else (the
      remap tables are cached per calibration); None leaves them as the lens made them.
    - threshold_mode: "otsu" (the lab's, global), "adaptive" (local: for uneven light) or
      "background" (pixels that differ from the learned empty table; needs `background`).
    - background: the empty table (vision.background): a learned frame, for the
      "background" mode and, in the blocks preset, for telling shadows from blocks;
      None: the blocks preset uses the searched area's dominant colour.
    - objects: "any" (the lab's: every component of min_area_px or more) or "blocks"
      (block-like components only; the others are dropped with their reason).
    - max_area_px: components above this are dropped as too big; None: no limit for
      "any", found from the sizes seen (or block_edge_px) for "blocks".
    - block_edge_px: a block's edge in pixels (the calibration's beta times the block's
      edge in cm), for the blocks preset's size range; None: from the sizes seen.
    """

    engine: Engine = "opencv"
    min_area_px: int | None = None
    roi_rc: RoiRC | None = None
    color_mode: bool = False
    fixed_threshold: int | None = None
    min_chroma_distance: float = MIN_CHROMA_DISTANCE
    undistort: Intrinsics | None = None
    threshold_mode: ThresholdMode = "otsu"
    background: Background | None = None
    objects: ObjectFilter = "any"
    max_area_px: int | None = None
    block_edge_px: float | None = None

    def __post_init__(self) -> None:
        if self.engine not in ENGINES:
            raise VisionError(f"unknown engine {self.engine!r}; expected one of {', '.join(ENGINES)}")
        if self.min_area_px is not None and self.min_area_px < 1:
            raise VisionError(f"the noise threshold is a pixel count >= 1, not {self.min_area_px}")
        if self.fixed_threshold is not None and not 0 <= self.fixed_threshold <= 255:
            raise VisionError(f"a grey threshold is 0..255, not {self.fixed_threshold}")
        if self.undistort is not None and not isinstance(self.undistort, Intrinsics):
            raise VisionError(f"undistort takes the camera's Intrinsics or None, not "
                              f"{type(self.undistort).__name__}")
        if self.threshold_mode not in THRESHOLD_MODES:
            raise VisionError(f"unknown threshold mode {self.threshold_mode!r}; expected one of "
                              f"{', '.join(THRESHOLD_MODES)}")
        if self.objects not in OBJECT_FILTERS:
            raise VisionError(f"unknown object filter {self.objects!r}; expected one of "
                              f"{', '.join(OBJECT_FILTERS)}")
        if self.background is not None and not isinstance(self.background, Background):
            raise VisionError(f"background takes a vision.background.Background or None, not "
                              f"{type(self.background).__name__}")
        if self.threshold_mode == "background" and (self.background is None or not self.background.learned):
            raise VisionError("the background mode needs a learned frame of the empty table "
                              "(learn the background first, or give one with --background)")
        if self.max_area_px is not None and self.max_area_px < 1:
            raise VisionError(f"the largest object is a pixel count >= 1, not {self.max_area_px}")
        if (self.max_area_px is not None and self.min_area_px is not None
                and self.max_area_px < self.min_area_px):
            raise VisionError(f"the largest object size ({self.max_area_px} px) is below the noise "
                              f"threshold ({self.min_area_px} px): expected max >= min")
        if self.block_edge_px is not None and not (self.block_edge_px > 0):
            raise VisionError(f"a block's edge is a positive number of pixels, not {self.block_edge_px}")

    @property
    def mode_text(self) -> str:
        """The mode in use, in a few words: the object table's title.

        >>> VisionParams().mode_text, VisionParams(objects="blocks", color_mode=True).mode_text
        ('global Otsu, any objects', 'global Otsu + colour, blocks')
        """
        mask = {"otsu": "global Otsu", "adaptive": "adaptive", "background": "background difference"}
        text = mask[self.threshold_mode] if self.fixed_threshold is None else f"grey <= {self.fixed_threshold}"
        if self.color_mode:
            text += " + colour"
        return f"{text}, {'blocks' if self.objects == 'blocks' else 'any objects'}"


def resolve_roi(roi_rc: RoiRC | None, shape: tuple[int, ...]) -> RoiRC:
    """The ROI clipped to the frame; the whole frame for None. Refuses an empty one.

    >>> resolve_roi((10, -5, 900, 100), (480, 640))
    (10, 0, 479, 100)
    >>> resolve_roi(None, (480, 640))
    (0, 0, 479, 639)
    """
    rows, cols = shape[0], shape[1]
    if roi_rc is None:
        return (0, 0, rows - 1, cols - 1)
    r0, c0, r1, c1 = (int(v) for v in roi_rc)
    if r0 > r1 or c0 > c1:
        raise VisionError(f"region of interest {roi_rc}: needs r0 <= r1 and c0 <= c1")
    clipped = (max(r0, 0), max(c0, 0), min(r1, rows - 1), min(c1, cols - 1))
    if clipped[0] > clipped[2] or clipped[1] > clipped[3]:
        raise VisionError(f"region of interest {roi_rc} lies outside the {rows}x{cols} image")
    return clipped


def check_roi(roi_rc: RoiRC, shape: tuple[int, ...]) -> RoiRC:
    """The ROI if it lies wholly inside the frame; VisionError naming the valid range if not.

    For an ROI typed by a user, who should hear that it misses the image rather
    than have it clipped (`resolve_roi`) behind their back.

    >>> check_roi((0, 0, 479, 639), (480, 640))
    (0, 0, 479, 639)
    >>> check_roi((-10, 0, 100, 100), (480, 640))
    Traceback (most recent call last):
    ...
    vision.errors.VisionError: region of interest -10,0,100,100 is not inside the image (480 rows, 640 cols): expected R0,C0,R1,C1 with 0 <= R0 <= R1 <= 479 and 0 <= C0 <= C1 <= 639 (rows then cols, inclusive)
    """
    rows, cols = shape[0], shape[1]
    r0, c0, r1, c1 = (int(v) for v in roi_rc)
    if not (0 <= r0 <= r1 < rows and 0 <= c0 <= c1 < cols):
        raise VisionError(
            f"region of interest {r0},{c0},{r1},{c1} is not inside the image ({rows} rows, "
            f"{cols} cols): expected R0,C0,R1,C1 with 0 <= R0 <= R1 <= {rows - 1} and "
            f"0 <= C0 <= C1 <= {cols - 1} (rows then cols, inclusive)"
        )
    return (r0, c0, r1, c1)
