"""The whole lab 5/6 pipeline on one frame, and the state a live view keeps between frames.

    frame -> (undistort) -> grayscale -> histogram (over the ROI) -> Otsu threshold
          -> object mask (+ colour-aware pixels) -> 4-connected labeling
          -> noise elimination -> object table, colours, crosshairs

`analyze` is a pure function of the frame, the parameters and the colour
memory of the previous frame; `VisionPipeline` keeps those two for a live
camera. A `VisionResult` holds everything a view shows: the four images,
the histogram and threshold, the object table, and answers "what object is
at (row, col)".
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from vision.background import Background
from vision.blocks import fill_glare, select_blocks
from vision.calibration.intrinsics import undistort
from vision.color_mode import board_bgr, board_chroma, luma_chroma
from vision.colors import ColorMemory, assign_colors
from vision.image_header import check_image_side
from vision.labeling import Components, label_components
from vision.modes import object_mask_for
from vision.objects import (
    TOO_BIG,
    TOO_SMALL,
    UNMEASURED,
    DroppedObject,
    VisionObject,
    auto_min_area,
    dropped_component,
    object_table,
    significant,
)
from vision.params import (
    THRESHOLD_MODES,
    RoiRC,
    ThresholdMode,
    VisionParams,
    check_roi,
    resolve_roi,
)
from vision.render import annotate, objects_image
from vision.shape import measure_shapes
from vision.teaching import LabelingTrace, labeling_walkthrough
from vision.threshold import (
    BgrImage,
    GrayImage,
    ObjectMask,
    binarize,
    check_image,
    gray_histogram,
    histogram_quantile,
    to_grayscale,
)

__all__ = [
    "THRESHOLD_MODES", "RoiRC", "ThresholdMode", "VisionParams", "VisionPipeline", "VisionResult",
    "analyze", "check_roi", "resolve_roi",
]


@dataclass(frozen=True, eq=False)
class VisionResult:
    """Everything one frame gave. Images are full-frame, (row, col) indexed.

    The four views of the lab: `color` (the frame), `gray`, `thresholded`
    (objects black on white) and `objects_view` (each significant object in
    its colour, crosshairs over the centroids). The last two, and the
    full-frame `labels`, are drawn the first time they are asked for: a
    camera frame whose views nobody shows costs only its analysis.
    """

    params: VisionParams
    color: BgrImage
    gray: GrayImage
    histogram: NDArray[np.int64]  # over the ROI
    threshold: int | None  # objects are z <= threshold; None: nothing to split
    mask: ObjectMask
    roi_rc: RoiRC
    components: Components  # of the ROI crop, before noise elimination
    min_area_px: int
    min_area_auto: bool
    objects: tuple[VisionObject, ...]
    color_memory: ColorMemory  # pass to the next frame for stable colours
    previous_memory: ColorMemory = field(repr=False)
    # The blocks preset's dropped components beyond the too-small ones, with their reasons
    # (all of them, with the too-small ones, are `dropped`).
    rejected: tuple[DroppedObject, ...] = ()
    # The searched area's mask as the mode made it, before the blocks preset (glare, shadows).
    source_mask: ObjectMask = field(kw_only=True, repr=False)

    def __repr__(self) -> str:
        rows, cols = self.gray.shape
        return (
            f"VisionResult({rows}x{cols}, threshold={self.threshold}, "
            f"objects={self.object_count}, noise={self.noise_count}, min_area_px={self.min_area_px})"
        )

    @cached_property
    def thresholded(self) -> GrayImage:
        """The manual's thresholded image: objects black on white."""
        return binarize(self.mask)

    @cached_property
    def labels(self) -> NDArray[np.int32]:
        """Full frame, all components (0 background), before noise elimination."""
        return _in_full_frame(self.components.labels, self.roi_rc, self.gray.shape)

    @cached_property
    def objects_view(self) -> BgrImage:
        """Each significant object in its colour on white, crosshairs over the centroids."""
        # The preset's rejected ones greyed (a shadow, a cable); the noise stays background,
        # as the manual draws it (hundreds of pegboard holes greyed would hide the view).
        return objects_image(self.labels, self.objects, self.components.count, dropped=self.rejected)

    @property
    def object_count(self) -> int:
        """The number of significant objects (lab 5.4.2 step 4)."""
        return len(self.objects)

    @property
    def noise_count(self) -> int:
        """Components dropped as noise (under the noise threshold; not the preset's rejected ones)."""
        return self.components.count - len(self.objects) - sum(1 for d in self.rejected if d.label)

    def views(self) -> Mapping[str, np.ndarray]:
        """The lab's four windows by name: color, gray, thresholded, objects (each drawn when read)."""
        return _Views(self)

    def object_at(self, row: int, col: int) -> VisionObject | None:
        """The significant object covering pixel (row, col), or None (background, noise, outside)."""
        r0, c0, r1, c1 = self.roi_rc
        if not (r0 <= row <= r1 and c0 <= col <= c1):
            return None
        label = int(self.components.labels[row - r0, col - c0])
        if label == 0:
            return None
        return next((obj for obj in self.objects if obj.label == label), None)

    def with_min_area(self, min_area_px: int | None) -> VisionResult:
        """The same frame with another noise threshold (None: automatic); no relabeling."""
        params = replace(self.params, min_area_px=min_area_px)
        # The blocks preset splits shadows off by the noise threshold: it starts again from
        # the mode's mask; the lab's "any" keeps the labeling.
        components = self.components if params.objects == "any" else None
        return _finish(
            params, self.color, self.gray, self.histogram, self.threshold, self.source_mask,
            self.roi_rc, components, self.previous_memory,
        )

    def walkthrough(self, roi_rc: RoiRC) -> LabelingTrace:
        """The two-pass labeling, step by step, on a small crop of this frame's mask."""
        r0, c0, r1, c1 = resolve_roi(roi_rc, self.mask.shape)
        return labeling_walkthrough(self.mask[r0 : r1 + 1, c0 : c1 + 1], (r0, c0))

    def annotated(self) -> BgrImage:
        """The frame with each object's box, id and a crosshair over its centroid."""
        return annotate(self.color, self.objects)

    @cached_property
    def dropped(self) -> tuple[DroppedObject, ...]:
        """Every component that is not an object, with its reason, largest first (ids 1..).

        Built when asked for: with the noise threshold at 1 px a pegboard has hundreds.
        """
        return dropped_objects(self)

    @cached_property
    def measured_objects(self) -> tuple[VisionObject, ...]:
        """The objects with their shapes (fill ratio, aspect ratio, angle, edge, mean colour).

        The blocks preset measures them to choose; the lab's "any" mode when this is read.
        """
        if all(obj.shape is not UNMEASURED for obj in self.objects):
            return self.objects
        labels = np.array([obj.label - 1 for obj in self.objects], np.int64)
        color_roi = np.ascontiguousarray(_crop(self.color, self.roi_rc))
        shapes = measure_shapes(self.components, labels, color_roi)
        return tuple(replace(obj, shape=shape) for obj, shape in zip(self.objects, shapes, strict=True))

    def to_json(self) -> dict[str, Any]:
        """The CLI's JSON: mode, threshold, object count, objects largest first, the dropped ones."""
        return {
            "mode": self.params.mode_text,
            "threshold": self.threshold,
            "object_count": self.object_count,
            "objects": [obj.to_json() for obj in self.measured_objects],
            "dropped": [obj.to_json() for obj in self.dropped],
        }


class _Views(Mapping[str, np.ndarray]):
    """The four views of a result, each drawn the first time it is read."""

    _ATTRIBUTES = {"color": "color", "gray": "gray", "thresholded": "thresholded", "objects": "objects_view"}

    def __init__(self, result: VisionResult) -> None:
        self._result = result

    def __getitem__(self, name: str) -> np.ndarray:
        return getattr(self._result, self._ATTRIBUTES[name])

    def __iter__(self) -> Iterator[str]:
        return iter(self._ATTRIBUTES)

    def __len__(self) -> int:
        return len(self._ATTRIBUTES)


def dropped_objects(result: VisionResult) -> tuple[DroppedObject, ...]:
    """The too-small components and the blocks preset's rejected ones, largest first, ids 1..

    >>> img = np.full((30, 30), 220, np.uint8); img[5:10, 5:10] = 10; img[20, 20] = 10
    >>> [d.to_json() for d in analyze(img, VisionParams(min_area_px=5)).dropped]
    [{'id': 1, 'area_px': 1, 'centroid_rc': [20.0, 20.0], 'reason': 'too small'}]
    """
    c = result.components
    taken = {obj.label for obj in result.objects} | {d.label for d in result.rejected if d.label}
    small = [i for i in np.flatnonzero(c.area_px < result.min_area_px).tolist() if i + 1 not in taken]
    entries = [dropped_component(c, i, TOO_SMALL, result.roi_rc[:2]) for i in small]
    entries += list(result.rejected)
    entries.sort(key=lambda d: -d.area_px)
    return tuple(replace(d, id=k) for k, d in enumerate(entries, start=1))


def _in_full_frame(crop: np.ndarray, roi_rc: RoiRC, shape: tuple[int, ...]) -> np.ndarray:
    """The ROI's image (labels, a mask) placed in a full frame of zeros (no copy for a whole-frame ROI)."""
    r0, c0, r1, c1 = roi_rc
    if (r0, c0, r1 + 1, c1 + 1) == (0, 0, shape[0], shape[1]):
        return crop
    full = np.zeros(shape[:2], crop.dtype)
    full[r0 : r1 + 1, c0 : c1 + 1] = crop
    return full


def analyze(
    image: np.ndarray, params: VisionParams | None = None, memory: ColorMemory | None = None
) -> VisionResult:
    """Run the pipeline on one BGR (or grey) frame.

    >>> img = np.full((40, 60, 3), 230, np.uint8); img[10:20, 5:25] = 30
    >>> res = analyze(img)
    >>> res.threshold, res.object_count, res.objects[0].centroid_rc, res.objects[0].bbox_rc
    (129, 1, (14.5, 14.5), (10, 5, 19, 24))
    """
    params = params or VisionParams()
    check_image(image, "frame")
    if image.ndim == 3 and image.shape[2] == 4:
        image = cv2.cvtColor(image, cv2.COLOR_BGRA2BGR)
    elif image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    if params.undistort is not None:
        image = undistort(image, params.undistort)
    if params.background is not None:
        params.background.check_fits(image.shape)
    chroma = None
    colour = params.color_mode and image.ndim == 3
    if colour:
        # One conversion for both: its luma is the grey image (within a level of to_grayscale).
        gray, cr, cb = luma_chroma(image)
    else:
        gray = to_grayscale(image)
    roi = resolve_roi(params.roi_rc, gray.shape)
    gray_roi, color_roi = _crop(gray, roi), _crop(image, roi)
    roi_rows_px, roi_cols_px = gray_roi.shape[:2]
    check_image_side(roi_rows_px, roi_cols_px, "frame" if gray_roi.shape == gray.shape else "the region of interest")
    hist = gray_histogram(gray_roi)
    table = None
    if colour:
        cr_roi, cb_roi = _crop(cr, roi), _crop(cb, roi)
        board = board_chroma(cr_roi, cb_roi)
        chroma = (cr_roi, cb_roi, board)
        # The board's colour for the blocks preset's shadow test, from what colour mode
        # found already: its chroma, and the grey histogram's median for its luma.
        table = Background(board_bgr(histogram_quantile(hist, 0.5), board))
    threshold, mask_roi = object_mask_for(params, color_roi, gray_roi, hist, roi[:2], chroma)
    components = (label_components(np.ascontiguousarray(mask_roi), params.engine)
                  if params.objects == "any" else None)
    color = image if image.ndim == 3 else to_bgr(image)
    return _finish(params, color, gray, hist, threshold, mask_roi, roi, components,
                   memory or ColorMemory(), table)


def to_bgr(gray: GrayImage) -> BgrImage:
    """A grey frame as a 3-channel one, for the colour view."""
    return np.repeat(gray[:, :, None], 3, axis=2)


def _crop(image: np.ndarray, roi: RoiRC) -> np.ndarray:
    """The ROI of an image (the image itself when the ROI is all of it)."""
    r0, c0, r1, c1 = roi
    if (r0, c0, r1 + 1, c1 + 1) == (0, 0, image.shape[0], image.shape[1]):
        return image
    return image[r0 : r1 + 1, c0 : c1 + 1]


def _finish(
    params: VisionParams,
    color: BgrImage,
    gray: GrayImage,
    hist: NDArray[np.int64],
    threshold: int | None,
    source_mask: ObjectMask,
    roi: RoiRC,
    components: Components | None,
    memory: ColorMemory,
    table: Background | None = None,
) -> VisionResult:
    """Noise elimination (and the blocks preset) and colours: the part a new noise threshold redoes.

    `source_mask` is the searched area's mask as the mode made it; `components` its
    labeling (None for the blocks preset, which labels its own mask); `table` the
    table's colour if known (else the preset finds the dominant one).
    """
    r0, c0, r1, c1 = roi
    color_roi = np.ascontiguousarray(_crop(color, roi))
    auto = params.min_area_px is None
    if components is None:  # the blocks preset: glare first, then the labeling it starts from
        filled = fill_glare(source_mask, _crop(gray, roi), hist)
        components = filled_components = label_components(np.ascontiguousarray(filled), params.engine)
    min_area = (
        auto_min_area(components.area_px, (r1 - r0 + 1) * (c1 - c0 + 1))
        if params.min_area_px is None
        else int(params.min_area_px)
    )
    rejected: tuple[DroppedObject, ...] = ()
    if params.objects == "blocks":
        selection = select_blocks(
            color_roi, components, min_area, params.background or table, params.max_area_px,
            params.block_edge_px, (r0, c0),
        )
        components, keep, shapes = selection.components, selection.keep, selection.shapes
        # The views show what the preset labeled: glare filled, shadows and necks taken out.
        mask_roi = filled if components is filled_components else components.labels > 0
        rejected = selection.rejected
    else:
        mask_roi = source_mask
        keep = significant(components, min_area)
        if params.max_area_px is not None:
            big = keep[components.area_px[keep] > params.max_area_px]
            keep = keep[components.area_px[keep] <= params.max_area_px]
            rejected = tuple(dropped_component(components, i, TOO_BIG, (r0, c0)) for i in big.tolist())
        shapes = None  # measured when asked for (measured_objects): most frames are only shown
    offset = np.array([r0, c0], np.float64)
    colors, new_memory = assign_colors(components.centroid_rc[keep] + offset, memory)
    objects = object_table(components, keep, colors, (r0, c0), shapes)
    return VisionResult(
        params=params, color=color, gray=gray, histogram=hist, threshold=threshold,
        mask=_in_full_frame(mask_roi, roi, gray.shape), roi_rc=roi, components=components,
        min_area_px=min_area, min_area_auto=auto, objects=objects, color_memory=new_memory,
        previous_memory=memory, rejected=rejected, source_mask=source_mask,
    )


class VisionPipeline:
    """The live state of a vision view: parameters and the last frame's colour memory.

    >>> pipe = VisionPipeline(VisionParams(min_area_px=5))
    >>> img = np.full((30, 30), 220, np.uint8); img[5:10, 5:10] = 10
    >>> pipe.process(img).object_count
    1
    >>> _ = pipe.set_min_area(50); pipe.process(img).object_count
    0
    """

    def __init__(self, params: VisionParams | None = None) -> None:
        self.params = params or VisionParams()
        self.memory = ColorMemory()
        self.last: VisionResult | None = None

    def process(self, image: np.ndarray) -> VisionResult:
        """Analyze a frame, keeping colours stable with the previous one."""
        result = analyze(image, self.params, self.memory)
        self.memory = result.color_memory
        self.last = result
        return result

    def set_params(self, **changes: Any) -> None:
        """Change parameters (engine, roi_rc, color_mode, ...) for the next frames."""
        self.params = replace(self.params, **changes)

    def set_min_area(self, min_area_px: int | None) -> VisionResult | None:
        """A new noise threshold (None: automatic); returns the last frame redone with it."""
        self.set_params(min_area_px=min_area_px)
        if self.last is None:
            return None
        self.last = self.last.with_min_area(min_area_px)
        self.memory = self.last.color_memory
        return self.last
