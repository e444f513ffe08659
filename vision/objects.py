"""Noise elimination and the object table (manual lab 5.4.2 steps 3-4, lab 6.4.1).

Objects smaller than a pixel count are noise (pegboard holes, specks) and go
back to the background. The count is set by hand or chosen automatically by
the same within-group-variance split as Otsu's threshold, applied to the
objects' sizes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vision.labeling import Components

# An object this large a fraction of the searched area is never called noise
# by the automatic split (so a view of blocks only keeps all of them); at
# 640x480 that is 307 px, a block of 3.2 cm seen at 14 px/cm is about 2000.
AUTO_KEEP_FRACTION = 0.001


@dataclass(frozen=True)
class VisionObject:
    """One significant object: id 1 is the largest.

    `label` is its value in the label image; `bbox_rc` is inclusive
    (r0, c0, r1, c1); `color_bgr` is its colour in the objects view, stable
    from frame to frame while the object stays put.
    """

    id: int
    label: int
    area_px: int
    centroid_rc: tuple[float, float]
    bbox_rc: tuple[int, int, int, int]
    color_bgr: tuple[int, int, int]

    def to_json(self) -> dict:
        """The CLI's JSON form.

        >>> VisionObject(1, 3, 10, (2.5, 4.0), (1, 2, 4, 6), (0, 0, 255)).to_json()
        {'id': 1, 'area_px': 10, 'centroid_rc': [2.5, 4.0], 'bbox_rc': [1, 2, 4, 6]}
        """
        return {
            "id": self.id,
            "area_px": self.area_px,
            "centroid_rc": [round(self.centroid_rc[0], 3), round(self.centroid_rc[1], 3)],
            "bbox_rc": list(self.bbox_rc),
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


def object_table(
    components: Components,
    indices: NDArray[np.int64],
    colors_bgr: list[tuple[int, int, int]],
    offset_rc: tuple[int, int] = (0, 0),
) -> tuple[VisionObject, ...]:
    """VisionObjects for the chosen components, ids 1.. in the given order."""
    dr, dc = offset_rc
    out = []
    for rank, (i, color) in enumerate(zip(indices.tolist(), colors_bgr, strict=True), start=1):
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
            )
        )
    return tuple(out)
