"""The labeling walk-through for a small crop: the manual's figures 5.3 and 5.4 as data.

A plain per-pixel loop on purpose: it is the lab's pseudocode step by step,
so the pane can show the labels after the first raster scan, each
equivalence as it is found, and the labels after the second scan. Crops are
limited to `MAX_CROP_PX` pixels, so the loop stays instant.

One deliberate difference from the pseudocode: the manual's table of
pointers (`*equiv[max] = *equiv[min]`) loses a merge when two groups that
were already merged with others meet again, since each group's cell is
overwritten only once. Here the table holds each label's parent and a
lookup follows parents to the root (the smallest equivalent label), which is
what the manual's `*equiv[...]` means to give.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vision.errors import VisionError
from vision.labeling import LabelImage
from vision.threshold import ObjectMask

MAX_CROP_PX = 64 * 64


@dataclass(frozen=True)
class Equivalence:
    """An equivalence noted in the first scan at pixel (row, col) of the crop.

    `left` and `above` are the neighbours' provisional labels; the larger of
    their roots, `merged`, now points at the smaller one, `kept`.
    """

    row: int
    col: int
    left: int
    above: int
    kept: int
    merged: int


@dataclass(frozen=True, eq=False)
class LabelingTrace:
    """The two raster scans on a crop whose top-left pixel is `origin_rc` in the frame.

    `first_pass` and `second_pass` are label images of the crop (0 background);
    `root_of[k]` is the final label of provisional label k (index 0 unused).

    >>> t = labeling_walkthrough(np.array([[1, 0, 1], [1, 1, 1]], bool))
    >>> t.first_pass.tolist(), t.second_pass.tolist()
    ([[1, 0, 2], [1, 1, 1]], [[1, 0, 1], [1, 1, 1]])
    >>> t.equivalences[0]
    Equivalence(row=1, col=2, left=1, above=2, kept=1, merged=2)
    """

    origin_rc: tuple[int, int]
    mask: ObjectMask
    first_pass: LabelImage
    equivalences: tuple[Equivalence, ...]
    root_of: NDArray[np.int32]
    second_pass: LabelImage

    @property
    def provisional_count(self) -> int:
        return int(self.root_of.shape[0] - 1)


def labeling_walkthrough(mask: ObjectMask, origin_rc: tuple[int, int] = (0, 0)) -> LabelingTrace:
    """Run the lab's two-pass, 4-connected labeling on a small boolean crop, recording it."""
    if not isinstance(mask, np.ndarray) or mask.ndim != 2 or mask.size == 0:
        raise VisionError("the walk-through needs a non-empty 2-D crop")
    if mask.size > MAX_CROP_PX:
        raise VisionError(
            f"a walk-through crop of {mask.shape[0]}x{mask.shape[1]} pixels is too large; "
            f"choose at most {MAX_CROP_PX} pixels (64x64)"
        )
    obj = mask.astype(bool)
    rows, cols = obj.shape
    labels = np.zeros((rows, cols), np.int32)
    parent = [0]  # parent[k]: label k's parent in the equivalence table

    def root(k: int) -> int:
        while parent[k] != k:
            k = parent[k]
        return k

    found: list[Equivalence] = []
    for r in range(rows):
        for c in range(cols):
            if not obj[r, c]:
                continue
            left = int(labels[r, c - 1]) if c > 0 else 0
            above = int(labels[r - 1, c]) if r > 0 else 0
            if not left and not above:
                parent.append(len(parent))
                labels[r, c] = len(parent) - 1
            elif not above:
                labels[r, c] = left
            elif not left:
                labels[r, c] = above
            else:
                root_left, root_above = root(left), root(above)
                kept, merged = min(root_left, root_above), max(root_left, root_above)
                labels[r, c] = kept
                if kept != merged:
                    parent[merged] = kept
                    found.append(Equivalence(r, c, left, above, kept, merged))
    first = labels.copy()
    root_of = np.array([root(k) for k in range(len(parent))], np.int32)
    second = root_of[labels].astype(np.int32)
    return LabelingTrace(
        (int(origin_rc[0]), int(origin_rc[1])), obj, first, tuple(found), root_of, second
    )
