"""Noise elimination and the object table (manual lab 5.4.2 steps 3-4, lab 6.4.1).

Objects smaller than a pixel count are noise (pegboard holes, specks) and go
back to the background. The count is set by hand or chosen automatically by
the same within-group-variance split as Otsu's threshold, applied to the
objects' sizes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from vision.labeling import Components

# An object this large a fraction of the searched area is never called noise
# by the automatic split (so a view of blocks only keeps all of them); at
# 640x480 that is 307 px, a block of 3.2 cm seen at 14 px/cm is about 2000.
AUTO_KEEP_FRACTION = 0.001


ObjectFilter = Literal["any", "blocks"]
"""Which components are objects: "any" (the lab's: every one of the minimum area or more) or
"blocks" (block-like ones only: compact, near-square, of the blocks' size, not a shadow)."""
OBJECT_FILTERS: tuple[ObjectFilter, ...] = ("any", "blocks")

# Why a component is not an object (DroppedObject.reason).
TOO_SMALL = "too small"
TOO_BIG = "too big"
ELONGATED = "elongated"
HOLLOW = "hollow"
ON_EDGE = "on the edge"
SHADOW = "shadow"
DROP_REASONS = (TOO_SMALL, TOO_BIG, ELONGATED, HOLLOW, ON_EDGE, SHADOW)


@dataclass(frozen=True)
class Shape:
    """What a component looks like beyond its size and place.

    - fill_ratio: its area over the area of its minimum-area (rotated) rectangle:
      1 for a filled square at any angle, pi/4 for a disc, low for a ring or a bent cable.
    - aspect_ratio: that rectangle's long side over its short side (>= 1).
    - angle_deg: the direction of the rectangle's long side, from the image's
      row axis toward its col axis, in [0, 180) (a square's is in [0, 90)).
    - touches_edge: some pixel lies on the border of the searched area (the ROI).
    - mean_bgr: the mean colour of its pixels in the frame.
    """

    fill_ratio: float
    aspect_ratio: float
    angle_deg: float
    touches_edge: bool
    mean_bgr: tuple[float, float, float]

    def to_json(self) -> dict:
        """The CLI's JSON fields.

        >>> Shape(0.98765, 1.02, 12.345, False, (10.0, 20.5, 30.25)).to_json()
        {'fill_ratio': 0.988, 'aspect_ratio': 1.02, 'angle_deg': 12.35, 'mean_bgr': [10.0, 20.5, 30.2]}
        """
        return {
            "fill_ratio": round(self.fill_ratio, 3),
            "aspect_ratio": round(self.aspect_ratio, 3),
            "angle_deg": round(self.angle_deg, 2),
            "mean_bgr": [round(v, 1) for v in self.mean_bgr],
        }


UNMEASURED = Shape(math.nan, math.nan, math.nan, False, (math.nan, math.nan, math.nan))
"""The shape of an object nobody measured (made by hand, in a test or a doctest)."""


@dataclass(frozen=True)
class VisionObject:
    """One significant object: id 1 is the largest.

    `label` is its value in the label image; `bbox_rc` is inclusive
    (r0, c0, r1, c1); `color_bgr` is its colour in the objects view, stable
    from frame to frame while the object stays put; `shape` its fill ratio,
    aspect ratio, orientation, edge contact and mean colour.
    """

    id: int
    label: int
    area_px: int
    centroid_rc: tuple[float, float]
    bbox_rc: tuple[int, int, int, int]
    color_bgr: tuple[int, int, int]
    shape: Shape = UNMEASURED

    def to_json(self) -> dict:
        """The CLI's JSON form (the shape's fields once it is measured).

        >>> VisionObject(1, 3, 10, (2.5, 4.0), (1, 2, 4, 6), (0, 0, 255)).to_json()
        {'id': 1, 'area_px': 10, 'centroid_rc': [2.5, 4.0], 'bbox_rc': [1, 2, 4, 6]}
        """
        out = {
            "id": self.id,
            "area_px": self.area_px,
            "centroid_rc": [round(self.centroid_rc[0], 3), round(self.centroid_rc[1], 3)],
            "bbox_rc": list(self.bbox_rc),
        }
        if self.shape is not UNMEASURED:
            out.update(self.shape.to_json())
        return out


@dataclass(frozen=True)
class DroppedObject:
    """A component that is not an object, and why (one of DROP_REASONS).

    `label` is its value in the result's label image, or 0 for a part that was
    split off a component (a shadow) and has no label of its own; `id` counts
    the dropped ones from 1, largest first.

    >>> DroppedObject(1, 0, 900, (10.0, 20.0), (0, 5, 20, 35), SHADOW).to_json()
    {'id': 1, 'area_px': 900, 'centroid_rc': [10.0, 20.0], 'reason': 'shadow'}
    """

    id: int
    label: int
    area_px: int
    centroid_rc: tuple[float, float]
    bbox_rc: tuple[int, int, int, int]
    reason: str
    shape: Shape = UNMEASURED

    def to_json(self) -> dict:
        return {
            "id": self.id,
            "area_px": self.area_px,
            "centroid_rc": [round(self.centroid_rc[0], 3), round(self.centroid_rc[1], 3)],
            "reason": self.reason,
        }


def split_sizes(area_px: NDArray[np.integer]) -> int:
    """The smallest size of the upper group in the best two-group split of log sizes.

    Sizes spread over orders of magnitude (holes of 30 px, blocks of 1000), so
    the split is made on log2(size). Returns 1 (keep everything) when there are
    fewer than two distinct sizes.

    >>> split_sizes(np.array([20, 25, 30, 22, 900, 1100]))
    900
    >>> split_sizes(np.array([50, 50]))
    1
    """
    sizes = np.sort(np.asarray(area_px))
    first = _split_index(sizes)
    return int(sizes[first]) if first else 1


def _split_index(sorted_sizes: NDArray[np.integer]) -> int:
    """Index of the first size of the upper group (0 when there is no split)."""
    n = sorted_sizes.size
    if n < 2 or sorted_sizes[0] == sorted_sizes[-1]:
        return 0
    values = np.log2(sorted_sizes.astype(np.float64))
    k = np.arange(1, n)  # split: values[:k] | values[k:]
    csum = np.cumsum(values)
    mean_low = csum[:-1] / k
    mean_high = (csum[-1] - csum[:-1]) / (n - k)
    var_b = (k / n) * (1 - k / n) * (mean_high - mean_low) ** 2
    # Only split between distinct sizes; equal maxima resolve to the lowest.
    var_b[values[1:] == values[:-1]] = -1.0
    return int(np.argmax(var_b >= var_b.max() * (1 - 1e-12))) + 1


def auto_min_area(area_px: NDArray[np.integer], searched_px: int) -> int:
    """The automatic noise threshold in pixels.

    Noise is the lower group of `split_sizes`. Two rules use the size of the
    searched area A: an object of AUTO_KEEP_FRACTION * A pixels or more is
    never noise, and when even the upper group's typical (median) object is
    smaller than that, the whole view is noise (a pegboard with no block on it).

    >>> auto_min_area(np.array([20, 25, 30, 900, 1100]), 640 * 480)  # holes and blocks
    307
    >>> auto_min_area(np.array([30, 63, 63, 64, 5]), 640 * 480)  # holes only: all noise
    307
    >>> auto_min_area(np.array([400, 1600, 1700]), 640 * 480) <= 400  # blocks only: keep all
    True
    """
    keep_above = max(1, int(AUTO_KEEP_FRACTION * searched_px))
    sizes = np.sort(np.asarray(area_px))
    if sizes.size == 0:
        return 1
    first = _split_index(sizes)
    upper_median = sizes[first + (sizes.size - first) // 2]
    if upper_median < keep_above:
        return keep_above
    return min(int(sizes[first]) if first else 1, keep_above)


def significant(components: Components, min_area_px: int) -> NDArray[np.int64]:
    """Indices (label - 1) of the objects with at least min_area_px pixels, largest first.

    >>> from vision.labeling import label_components
    >>> c = label_components(np.array([[1, 0, 1, 1]], bool))
    >>> significant(c, 1).tolist(), significant(c, 2).tolist()
    ([1, 0], [1])
    """
    keep = np.flatnonzero(components.area_px >= min_area_px)
    # Stable sort on -area: equal areas stay in raster order.
    return keep[np.argsort(-components.area_px[keep], kind="stable")]


def dropped_component(components: Components, index: int, reason: str,
                      offset_rc: tuple[int, int] = (0, 0), shape: Shape = UNMEASURED) -> DroppedObject:
    """Component `index` (label - 1) as dropped for `reason`, in frame coordinates (id given later).

    >>> from vision.labeling import label_components
    >>> c = label_components(np.array([[0, 1, 1]], bool))
    >>> dropped_component(c, 0, TOO_SMALL, (10, 20)).to_json()
    {'id': 0, 'area_px': 2, 'centroid_rc': [10.0, 21.5], 'reason': 'too small'}
    """
    dr, dc = offset_rc
    r0, c0, r1, c1 = (int(v) for v in components.bbox_rc[index])
    return DroppedObject(
        0, index + 1, int(components.area_px[index]),
        (float(components.centroid_rc[index, 0]) + dr, float(components.centroid_rc[index, 1]) + dc),
        (r0 + dr, c0 + dc, r1 + dr, c1 + dc), reason, shape,
    )


def object_table(
    components: Components,
    indices: NDArray[np.int64],
    colors_bgr: list[tuple[int, int, int]],
    offset_rc: tuple[int, int] = (0, 0),
    shapes: Sequence[Shape] | None = None,
) -> tuple[VisionObject, ...]:
    """VisionObjects for the chosen components, ids 1.. in the given order (with their shapes)."""
    dr, dc = offset_rc
    shapes = shapes if shapes is not None else [UNMEASURED] * len(indices)
    out = []
    for rank, (i, color, shape) in enumerate(
        zip(indices.tolist(), colors_bgr, shapes, strict=True), start=1
    ):
        r, c = components.centroid_rc[i]
        r0, c0, r1, c1 = components.bbox_rc[i].tolist()
        out.append(
            VisionObject(
                id=rank,
                label=i + 1,
                area_px=int(components.area_px[i]),
                centroid_rc=(float(r) + dr, float(c) + dc),
                bbox_rc=(r0 + dr, c0 + dc, r1 + dr, c1 + dc),
                color_bgr=color,
                shape=shape,
            )
        )
    return tuple(out)
