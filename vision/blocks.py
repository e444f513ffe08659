"""The `blocks` preset: of the dark (and coloured) components, the ones that are blocks.

On a real table the object mask holds far more than blocks: the arm's
shadow, a cable, the robot's base, the pegboard's holes, glare splitting a
glossy block. The lab's noise threshold removes only the small ones. This
preset, step by step, on the searched area:

1. Glare: near-white pixels that a small closing of the mask covers (a
   highlight across a block) join the block, so it is not split in two.
2. Label the mask; components under the noise threshold are "too small".
3. Shadows: in each remaining component, the pixels that have the table's
   chromaticity, darker (vision.background.shadow_pixels, against the learned
   empty table or the area's dominant colour) are taken out; a shadow part of
   the noise threshold's size or more is dropped as "shadow", and what is left
   (a block the shadow touched) is labeled again.
4. Shape: a component touching the area's border is "on the edge", one whose
   rectangle is long "elongated", one filling little of it "hollow".
5. Size: a block's area is expected from `block_edge_px` (the calibration's
   beta times the block's edge), or else is the median of the compact,
   near-square components seen; outside SIZE_RANGE of it a component is
   "too big" or "too small". `max_area_px` given by hand replaces the upper bound.

>>> frame = np.full((120, 160, 3), 235, np.uint8)
>>> frame[20:40, 20:40] = (40, 40, 150)         # a red block
>>> frame[20:40, 60:80] = (150, 40, 40)         # a blue block
>>> frame[50:110, 100:150] = (118, 118, 118)    # a shadow: the table's grey, half as bright
>>> frame[90:94, 0:160] = 30                    # a cable across the view, over the shadow
>>> gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
>>> from vision.labeling import label_components
>>> mask = fill_glare(gray < 140, gray)
>>> sel = select_blocks(frame, label_components(mask), min_area_px=20)
>>> [(round(r), round(c)) for r, c in sel.components.centroid_rc[sel.keep]]
[(30, 30), (30, 70)]
>>> sorted(d.reason for d in sel.rejected)
['on the edge', 'shadow']
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from vision.background import Background, shadow_pixels
from vision.cv_types import u8
from vision.labeling import Components, replace_components
from vision.objects import (
    ELONGATED,
    HOLLOW,
    ON_EDGE,
    SHADOW,
    TOO_BIG,
    TOO_SMALL,
    UNMEASURED,
    DroppedObject,
    Shape,
    dropped_component,
)
from vision.shape import measure_shape
from vision.threshold import BgrImage, GrayImage, ObjectMask, as_mask, histogram_quantile

# A highlight: a pixel brighter than nearly all of the view (GLARE_ABOVE levels over its
# 99th percentile, between these levels) is glare, not table, where it lies within
# GLARE_CLOSE_PX of object pixels on both sides. Relative, because JPEG's ringing takes a
# streak of 255 down to the 240s, and a dim view's board is far below that.
GLARE_LEVELS = (240, 250)
GLARE_ABOVE = 5
GLARE_MIN_PX = 10
GLARE_CLOSE_PX = 7
# A block's rectangle is near square and well filled at any turn (a square fills it,
# a disc pi/4 of it); a cable is long, a bent one or a ring fills little.
MAX_ASPECT_RATIO = 1.6
MIN_FILL_RATIO = 0.7
# A block's area is within this range of the typical block's (tilt, perspective and a
# peg that a grey threshold leaves out change it by much less).
SIZE_RANGE = (0.5, 2.0)
# Touching blocks are parted by an opening with a disc of this fraction of a block's edge
# as its radius: the neck between two blocks, or a shadow's crescent, is thinner than that.
SPLIT_RADIUS_FRACTION = 0.25
# A component filling this much of its upright box, of at most this aspect, has a block's
# shape without measuring its rotated rectangle (see _upright_square).
UPRIGHT_FILL = 0.85
UPRIGHT_ASPECT = 1.3
# ...and where the neck is wider, by their cores: the pixels at least this fraction of the
# largest distance to the outside (two blocks' centres, not their neck).
CORE_FRACTION = 0.7


@dataclass(frozen=True, eq=False)
class BlockSelection:
    """What the preset found in the searched area.

    `components` (in the searched area's coordinates) are after glare, shadows and
    parting (what the views show), `keep` the blocks' component indices largest first,
    with their `shapes` (UNMEASURED where an upright square needed no measuring);
    `rejected` the components dropped for a reason other than the noise threshold
    (label 0 for a shadow part), already in frame coordinates.
    """

    components: Components
    keep: NDArray[np.int64]
    shapes: tuple[Shape, ...]
    rejected: tuple[DroppedObject, ...]


def fill_glare(mask: ObjectMask, gray: GrayImage, histogram: NDArray[np.integer] | None = None) -> ObjectMask:
    """The mask with the glare pixels that lie between object pixels added.

    `histogram`, the grey image's, sets the glare level (see GLARE_LEVELS) and tells at
    no cost that there is none; without it the level is the highest.

    >>> m = np.zeros((12, 9), bool); m[1:11, 1:4] = m[1:11, 5:8] = True
    >>> g = np.full((12, 9), 200, np.uint8); g[:, 4] = 255  # a highlight down the middle
    >>> fill_glare(m, g)[5].astype(int).tolist()
    [0, 1, 1, 1, 1, 1, 1, 1, 0]
    """
    level = glare_level(histogram) if histogram is not None else GLARE_LEVELS[1]
    if histogram is not None and histogram[level:].sum() < GLARE_MIN_PX:
        return mask  # from the histogram alone: no glare worth a look
    glare = u8(cv2.compare(gray, level, cv2.CMP_GE))  # type: ignore[call-overload]  # OpenCV takes a scalar src2; its stubs name arrays only
    points = cv2.findNonZero(glare)
    if points is None or len(points) < GLARE_MIN_PX:  # a few noisy pixels split nothing
        return mask
    # The closing only around the glare (its box, and the kernel's reach beyond it).
    left, top, width, height = cv2.boundingRect(points)
    r0, c0 = max(top - GLARE_CLOSE_PX, 0), max(left - GLARE_CLOSE_PX, 0)
    r1, c1 = top + height + GLARE_CLOSE_PX, left + width + GLARE_CLOSE_PX
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (GLARE_CLOSE_PX, GLARE_CLOSE_PX))
    closed = cv2.morphologyEx(np.ascontiguousarray(mask[r0:r1, c0:c1]).view(np.uint8), cv2.MORPH_CLOSE,
                              kernel)
    filled = mask.copy()
    filled[r0:r1, c0:c1] |= closed.view(np.bool_) & as_mask(glare[r0:r1, c0:c1])
    return filled


def glare_level(histogram: NDArray[np.integer]) -> int:
    """The grey level from which a pixel is glare in a view of this histogram.

    >>> h = np.zeros(256, np.int64); h[200] = 990; h[230] = 10  # a dim view
    >>> glare_level(h), glare_level(np.bincount([245] * 99 + [255], minlength=256))
    (240, 250)
    """
    p99 = histogram_quantile(histogram, 0.99)
    low, high = GLARE_LEVELS
    return min(max(p99 + GLARE_ABOVE, low), high)


def _table_under(background: Background, offset_rc: tuple[int, int], box: tuple[int, int, int, int]):
    """The empty table under a box of the searched area: a crop of the learned frame, or its colour."""
    if background.image_bgr is None:
        return background.color_bgr
    dr, dc = offset_rc
    r0, c0, r1, c1 = box
    return background.image_bgr[r0 + dr : r1 + dr + 1, c0 + dc : c1 + dc + 1]


def _remove_shadows(
    frame: BgrImage, components: Components, candidates: NDArray[np.int64],
    background: Background, min_area_px: int, offset_rc: tuple[int, int],
) -> tuple[dict[int, ObjectMask], list[DroppedObject]]:
    """Each candidate that holds shadow pixels, with what of it is left (over its box), and the
    shadow parts of the noise threshold's size or more."""
    dr, dc = offset_rc
    kept: dict[int, ObjectMask] = {}
    shadows: list[DroppedObject] = []
    for i in candidates.tolist():
        r0, c0, r1, c1 = (int(v) for v in components.bbox_rc[i])
        pixels = components.labels[r0 : r1 + 1, c0 : c1 + 1] == i + 1
        shadow = pixels & shadow_pixels(frame[r0 : r1 + 1, c0 : c1 + 1],
                                        _table_under(background, offset_rc, (r0, c0, r1, c1)))
        shadow8 = shadow.view(np.uint8)
        count = cv2.countNonZero(shadow8)
        if not count:
            continue
        kept[i] = pixels & ~shadow
        if count >= min_area_px:
            moments = cv2.moments(shadow8, binaryImage=True)
            left, top, width, height = cv2.boundingRect(shadow8)
            shadows.append(DroppedObject(
                0, 0, count,
                (moments["m01"] / moments["m00"] + r0 + dr, moments["m10"] / moments["m00"] + c0 + dc),
                (top + r0 + dr, left + c0 + dc, top + height - 1 + r0 + dr, left + width - 1 + c0 + dc),
                SHADOW))
    return kept, shadows


def _shape_reason(shape: Shape) -> str | None:
    if shape.touches_edge:
        return ON_EDGE
    if shape.aspect_ratio > MAX_ASPECT_RATIO:
        return ELONGATED
    if shape.fill_ratio < MIN_FILL_RATIO:
        return HOLLOW
    return None


def select_blocks(
    frame: BgrImage,
    components: Components,
    min_area_px: int,
    background: Background | None = None,
    max_area_px: int | None = None,
    block_edge_px: float | None = None,
    offset_rc: tuple[int, int] = (0, 0),
) -> BlockSelection:
    """The blocks among the components of a mask (see the module docstring), and why the others are not.

    `components` labels the searched area's mask after `fill_glare`; `frame` is that
    area of the frame; `offset_rc` its top-left corner in the frame (for the learned
    background and the dropped ones' coordinates). Without a `background`, the
    area's dominant colour is the table's (found only if some component needs it).
    """
    candidates = np.flatnonzero(components.area_px >= min_area_px)
    shapes, reasons, block_area = _classify(components, candidates, frame, max_area_px, block_edge_px)
    # A shadow, alone or holding a block, has the table's colour, darker, on the whole
    # (its mean); one much bigger than a block may hold a shadow whatever its mean. Only
    # those are tested pixel by pixel: a block, a cable or a hole costs nothing more.
    suspects: list[int] = []
    if candidates.size:
        table = background or Background.dominant(frame)
        # An unmeasured one fills most of its box: the box's mean colour is near enough here.
        means = np.array([shapes[i].mean_bgr if i in shapes else _box_mean(components, i, frame)
                          for i in candidates.tolist()], np.float64).reshape(-1, 1, 3)
        # Means of uint8 pixels are within 0..255: rounding is all they need.
        shadow_like = shadow_pixels(np.rint(means).astype(np.uint8), table.color_bgr)
        suspects = [i for i, dark in zip(candidates.tolist(), shadow_like[:, 0].tolist(), strict=True)
                    if dark or reasons[i] == TOO_BIG]
    shadows: list[DroppedObject] = []
    if suspects:
        kept, shadows = _remove_shadows(frame, components, np.array(suspects, np.int64), table,
                                        min_area_px, offset_rc)
        if kept:
            components, changed = replace_components(components, kept)
            candidates = np.flatnonzero(components.area_px >= min_area_px)
            shapes, reasons, block_area = _classify(components, candidates, frame, max_area_px,
                                                    block_edge_px, known=_unchanged(shapes, changed))
    split = _split_touching(components, candidates, reasons, block_area, min_area_px, shapes)
    if split:  # touching blocks (or a block and a thin shadow) came apart
        components, changed = replace_components(components, split)
        candidates = np.flatnonzero(components.area_px >= min_area_px)
        shapes, reasons, _ = _classify(components, candidates, frame, max_area_px, block_edge_px,
                                       block_area, known=_unchanged(shapes, changed))
    passed = [i for i in candidates.tolist() if reasons[i] is None]
    keep = np.array(sorted(passed, key=lambda i: -components.area_px[i]), np.int64)
    rejected = [dropped_component(components, i, reason, offset_rc, shapes.get(i, UNMEASURED))
                for i in candidates.tolist() if (reason := reasons[i]) is not None]
    return BlockSelection(components, keep, tuple(shapes.get(i, UNMEASURED) for i in keep.tolist()),
                          tuple(rejected + shadows))


def _box_mean(components: Components, index: int, frame: BgrImage) -> tuple[float, ...]:
    r0, c0, r1, c1 = components.bbox_rc[index].tolist()
    return cv2.mean(frame[r0 : r1 + 1, c0 : c1 + 1])[:3]


def _upright_square(components: Components, index: int, rows: int, cols: int) -> bool:
    """Whether a component fills most of its (upright) bounding box, near square, off the edge.

    Such a component passes the shape tests without its rotated rectangle being
    found: that rectangle is no larger than the box (so it is filled at least as
    well) and, at UPRIGHT_FILL and UPRIGHT_ASPECT, no rectangle longer than
    MAX_ASPECT_RATIO fits a box that it fills so well at any turn.
    """
    r0, c0, r1, c1 = components.bbox_rc[index].tolist()
    if r0 == 0 or c0 == 0 or r1 == rows - 1 or c1 == cols - 1:
        return False
    h, w = r1 - r0 + 1, c1 - c0 + 1
    return (components.area_px[index] >= UPRIGHT_FILL * h * w
            and max(h, w) <= UPRIGHT_ASPECT * min(h, w))


def _unchanged(shapes: dict[int, Shape], changed: set[int]) -> dict[int, Shape]:
    """The shapes still true after replace_components changed (or moved) the `changed` ones."""
    return {i: s for i, s in shapes.items() if i not in changed}


def _classify(
    components: Components, candidates: NDArray[np.int64], frame: BgrImage,
    max_area_px: int | None, block_edge_px: float | None, block_area: float | None = None,
    known: dict[int, Shape] | None = None,
) -> tuple[dict[int, Shape], dict[int, str | None], float | None]:
    """Each candidate's shape (`known` ones are not measured again; one that fills most of a
    near-square upright box is a block's shape without measuring: its `Shape` is measured
    when asked for), its reason to drop it (None: a block), and the typical block's area."""
    known = known or {}
    shapes: dict[int, Shape] = {}
    reasons: dict[int, str | None] = {}
    rows, cols = components.labels.shape
    for i in candidates.tolist():
        if i not in known and _upright_square(components, i, rows, cols):
            reasons[i] = None
            continue
        shapes[i] = known.get(i) or measure_shape(components, i, frame)
        reasons[i] = _shape_reason(shapes[i])
    if block_area is None:
        block_area = _block_area_px(components, reasons, block_edge_px)
    low = SIZE_RANGE[0] * block_area if block_area else 0.0
    high = max_area_px if max_area_px is not None else (SIZE_RANGE[1] * block_area if block_area else None)
    for i in candidates.tolist():
        area = components.area_px[i]
        if reasons[i] in (None, ELONGATED, HOLLOW) and high is not None and area > high:
            reasons[i] = TOO_BIG
        elif reasons[i] is None and area < low:
            reasons[i] = TOO_SMALL
    return shapes, reasons, block_area


def _split_touching(
    components: Components, candidates: NDArray[np.int64], reasons: dict[int, str | None],
    block_area: float | None, min_area_px: int, shapes: dict[int, Shape] | None = None,
) -> dict[int, ObjectMask]:
    """Touching blocks parted: each component dropped for its shape or size is
    opened with a disc a quarter of a block's edge across its radius, which cuts the narrow
    neck between two touching blocks and a thin shadow or highlight off a block (a cluster of
    blocks on the edge is tried too: one of them touching the edge does not make the others
    so). The opened
    component replaces the original only when it parts into several pieces of the noise
    threshold's size, or, for a component of the wrong shape, leaves one piece (a block with
    a fringe); a cable, which the opening wipes out, stays as it was (dropped for its shape).
    """
    if not block_area:
        return {}
    radius = max(2, int(round(np.sqrt(block_area) * SPLIT_RADIUS_FRACTION)))
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    out: dict[int, ObjectMask] = {}
    for i in candidates.tolist():
        on_edge_cluster = reasons[i] == ON_EDGE and components.area_px[i] > SIZE_RANGE[1] * block_area
        if reasons[i] not in (TOO_BIG, ELONGATED, HOLLOW) and not on_edge_cluster:
            continue
        if shapes and i in shapes and _thickness_px(components.area_px[i], shapes[i]) < 2 * radius:
            continue  # thinner than the disc (a cable): the opening would leave nothing
        r0, c0, r1, c1 = (int(v) for v in components.bbox_rc[i])
        # A margin of the disc's radius: the opening must not see the crop's border as background.
        pr0, pc0 = max(r0 - radius, 0), max(c0 - radius, 0)
        pixels = (components.labels[pr0 : r1 + radius + 1, pc0 : c1 + radius + 1] == i + 1)
        opened = _part_wide_necks(u8(cv2.morphologyEx(pixels.view(np.uint8), cv2.MORPH_OPEN, disc)))
        _, _, stats, _ = cv2.connectedComponentsWithStats(opened, connectivity=4)
        pieces = int((stats[1:, cv2.CC_STAT_AREA] >= min_area_px).sum())
        # One piece is a block with a fringe cut off only if its shape was the trouble; a
        # block too big, or a cluster on the edge, that stays in one piece stays as it was.
        if pieces == 0 or pieces == 1 and reasons[i] not in (ELONGATED, HOLLOW):
            continue
        out[i] = opened.view(np.bool_)[r0 - pr0 : r1 - pr0 + 1, c0 - pc0 : c1 - pc0 + 1]
    return out


def _thickness_px(area_px: int, shape: Shape) -> float:
    """A component's mean thickness: its area over its rotated rectangle's long side.

    >>> _thickness_px(400, Shape(1.0, 4.0, 0.0, False, (0.0, 0.0, 0.0)))  # a 40 x 10 bar
    10.0
    """
    long_px = np.sqrt(area_px / shape.fill_ratio * shape.aspect_ratio)
    return float(area_px / long_px)


def _part_wide_necks(pixels: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """Pixels (0/1) with a cut between blobs joined by a neck wider than the opening cut.

    The cores of the blobs are where the distance to the outside is at least
    CORE_FRACTION of its largest; with two cores or more, every pixel goes to its
    nearest core and the pixels where two cores' regions meet are cleared.

    >>> two = np.zeros((20, 40), np.uint8)
    >>> cv2.circle(two, (10, 10), 8, 1, -1) is not None and cv2.circle(two, (26, 10), 8, 1, -1) is not None
    True
    >>> cv2.connectedComponents(_part_wide_necks(two), connectivity=4)[0] - 1
    2
    """
    dist = cv2.distanceTransform(pixels, cv2.DIST_L2, 5)
    cores = (dist >= CORE_FRACTION * float(dist.max())).view(np.uint8)
    if cv2.connectedComponents(cores, connectivity=8)[0] <= 2:
        return pixels
    _, nearest = cv2.distanceTransformWithLabels(1 - cores, cv2.DIST_L2, 5,
                                                 labelType=cv2.DIST_LABEL_CCOMP)
    cut = np.zeros(pixels.shape, bool)
    cut[:, 1:] |= nearest[:, 1:] != nearest[:, :-1]
    cut[1:, :] |= nearest[1:, :] != nearest[:-1, :]
    return pixels & ~cut.view(np.uint8)


def _block_area_px(components: Components, reasons: dict[int, str | None],
                   block_edge_px: float | None) -> float | None:
    """The typical block's area: from its edge in pixels, else the median of the block-shaped ones."""
    if block_edge_px is not None:
        return float(block_edge_px) ** 2
    areas = sorted(int(components.area_px[i]) for i, reason in reasons.items() if reason is None)
    if not areas:
        return None
    middle = len(areas) // 2
    return float(areas[middle]) if len(areas) % 2 else (areas[middle - 1] + areas[middle]) / 2
