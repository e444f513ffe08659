"""4-connected component labeling: the lab's two-pass algorithm in numpy, and OpenCV's.

Both engines return the same `Components`: a label image (0 = background,
1..n = objects, numbered in raster order of each object's first pixel) and
per-object statistics from image moments. The partition of the pixels is the
same for both; tests compare partitions, not label numbers.

The numpy engine follows lab 5.4.2 on runs instead of pixels, so that no
Python loop visits a pixel:

1. First raster scan. Within a row, consecutive object pixels take their
   left neighbour's label, so each horizontal run of object pixels gets one
   provisional label. A run touching a run in the row above (4-connectivity:
   sharing at least one column) is an equivalence, as in the manual's
   "Left is object and Above is object" case. Runs and touching pairs are
   found for the whole image at once with `np.diff` and `np.searchsorted`.
2. Resolve the equivalence table: union-find over the pairs, the smaller
   label becoming the root (the manual's smallerbaselabel), by rounds of
   hooking and pointer jumping, each round one numpy pass over the pairs.
3. Second raster scan: every pixel takes its run's root label.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from vision.cv_types import i32
from vision.errors import VisionError
from vision.threshold import ObjectMask

Engine = Literal["numpy", "opencv"]
ENGINES: tuple[Engine, ...] = ("numpy", "opencv")

_TOP_LEFT_TOP_LEFT = [cv2.CC_STAT_TOP, cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP, cv2.CC_STAT_LEFT]
_HEIGHT_WIDTH = [cv2.CC_STAT_HEIGHT, cv2.CC_STAT_WIDTH]

_INT32_MAX = int(np.iinfo(np.int32).max)

LabelImage = NDArray[np.int32]
"""(rows, cols) int32: 0 background, 1..n the object each pixel belongs to."""


@dataclass(frozen=True, eq=False)
class Components:
    """Every 4-connected object of a mask, before noise elimination.

    Arrays are indexed by label - 1. Centroids are first moments over the
    zeroth, m10/m00 and m01/m00 (SH&V 11.5), as (row, col) in pixels.
    Bounding boxes are inclusive: rows bbox_rc[i, 0]..bbox_rc[i, 2].

    >>> c = label_components(np.array([[1, 1, 0], [0, 0, 1]], bool), "numpy")
    >>> c.count, c.area_px.tolist(), c.centroid_rc.tolist()
    (2, [2, 1], [[0.0, 0.5], [1.0, 2.0]])
    """

    labels: LabelImage
    area_px: NDArray[np.int64]
    centroid_rc: NDArray[np.float64]  # (n, 2)
    bbox_rc: NDArray[np.int32]  # (n, 4): r0, c0, r1, c1 inclusive

    @property
    def count(self) -> int:
        return int(self.area_px.shape[0])


def label_components(mask: ObjectMask, engine: Engine = "opencv") -> Components:
    """Label the 4-connected objects of a boolean mask with the chosen engine.

    >>> label_components(np.ones((2, 3), bool)).count
    1
    """
    if not isinstance(mask, np.ndarray) or mask.ndim != 2 or mask.dtype != np.bool_:
        raise VisionError("labeling needs a 2-D boolean object mask")
    if engine == "numpy":
        return label_numpy(mask)
    if engine == "opencv":
        return label_opencv(mask)
    raise VisionError(f"unknown labeling engine {engine!r}; expected one of {', '.join(ENGINES)}")


def label_opencv(mask: ObjectMask) -> Components:
    """`cv2.connectedComponents` with connectivity 4, and the statistics from the object pixels.

    OpenCV's connectedComponentsWithStats visits every pixel of the frame twice
    to sum its moments; the objects are a small part of a table's frame, so the
    statistics are summed here over their pixels only (np.bincount), which is
    the same numbers (integer sums, exact in float64) for less than half the time.

    >>> label_opencv(np.array([[1, 0, 1]], bool)).count
    2
    """
    rows, cols = mask.shape
    if rows == 0 or cols == 0:
        return _empty(mask.shape)
    mask8 = np.ascontiguousarray(mask).view(np.uint8)
    n, labels = cv2.connectedComponents(mask8, connectivity=4, ltype=cv2.CV_32S)
    labels32 = i32(labels)
    return Components(labels32, *component_stats(labels32, n - 1, mask8))


def component_stats(
    labels: LabelImage, count: int, mask8: NDArray[np.uint8]
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.int32]]:
    """(area_px, centroid_rc, bbox_rc) of labels 1..count, summed over the mask's horizontal runs.

    A run of object pixels has one label, so the sums over a few thousand runs
    (its length, its row times its length, its middle column times its length)
    give the same numbers as sums over every pixel: integers and halves, exact
    in float64.

    >>> lab = np.array([[1, 1, 0], [0, 0, 2]], np.int32)
    >>> a, c, b = component_stats(lab, 2, (lab > 0).view(np.uint8))
    >>> a.tolist(), c.tolist(), b.tolist()
    ([2, 1], [[0.0, 0.5], [1.0, 2.0]], [[0, 0, 0, 1], [1, 2, 1, 2]])
    """
    row, start, end = opencv_runs(mask8)
    if not row.size:
        return np.zeros(0, np.int64), np.zeros((0, 2), np.float64), np.zeros((0, 4), np.int32)
    index = labels[row, start] - 1
    length = (end - start).astype(np.float64)
    area = np.bincount(index, weights=length, minlength=count)
    centroid = np.empty((count, 2), np.float64)
    centroid[:, 0] = np.bincount(index, weights=row * length, minlength=count) / area
    centroid[:, 1] = np.bincount(index, weights=(start + end - 1) * length, minlength=count) / (2 * area)
    # Contiguous int32 arrays of the values' type: ufunc.at's fast path.
    r0, c0 = np.full(count, _INT32_MAX, np.int32), np.full(count, _INT32_MAX, np.int32)
    r1, c1 = np.full(count, -1, np.int32), np.full(count, -1, np.int32)
    np.minimum.at(r0, index, row)
    np.minimum.at(c0, index, start)
    np.maximum.at(r1, index, row)
    np.maximum.at(c1, index, end - 1)
    return area.astype(np.int64), centroid, np.stack([r0, c0, r1, c1], axis=1)


def opencv_runs(mask8: NDArray[np.uint8]) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]:
    """(row, start_col, end_col) of each horizontal run of non-zero pixels, raster order, end exclusive.

    Where a pixel differs from its left neighbour (a zero column padded on each
    side) a run starts or ends; OpenCV finds those few points in raster order,
    starts and ends alternating along each row.

    >>> opencv_runs(np.array([[0, 1, 1, 0, 1], [1, 1, 1, 1, 1]], np.uint8))
    (array([0, 0, 1], dtype=int32), array([1, 4, 0], dtype=int32), array([3, 5, 5], dtype=int32))
    """
    padded = cv2.copyMakeBorder(mask8, 0, 0, 1, 1, cv2.BORDER_CONSTANT, value=0)
    edges = cv2.compare(padded[:, 1:], padded[:, :-1], cv2.CMP_NE)
    found = cv2.findNonZero(edges)
    if found is None:
        empty = np.zeros(0, np.int32)
        return empty, empty, empty
    points = i32(found).reshape(-1, 2)
    return points[0::2, 1], points[0::2, 0], points[1::2, 0]


@dataclass(frozen=True, eq=False)
class Runs:
    """Horizontal runs of object pixels in raster order; ends are exclusive."""

    row: NDArray[np.int64]
    start_col: NDArray[np.int64]
    end_col: NDArray[np.int64]

    @property
    def length(self) -> NDArray[np.int64]:
        return self.end_col - self.start_col


def find_runs(mask: ObjectMask) -> Runs:
    """The runs of True in each row, for the whole image in one pass.

    >>> r = find_runs(np.array([[0, 1, 1, 0, 1], [1, 1, 1, 1, 1]], bool))
    >>> r.row.tolist(), r.start_col.tolist(), r.end_col.tolist()
    ([0, 0, 1], [1, 4, 0], [3, 5, 5])
    """
    rows, cols = mask.shape
    m8 = np.ascontiguousarray(mask).view(np.int8)
    # +1 where a run starts, -1 one past where it ends; a column on each side
    # of every row keeps runs from wrapping onto the next row.
    edges = np.empty((rows, cols + 1), np.int8)
    edges[:, 0] = m8[:, 0]
    np.subtract(m8[:, 1:], m8[:, :-1], out=edges[:, 1:cols])
    np.negative(m8[:, -1], out=edges[:, cols])
    flips = np.flatnonzero(edges)
    # Starts and ends alternate within every row.
    starts, ends = flips[0::2], flips[1::2]
    stride = cols + 1
    row = starts // stride
    return Runs(row, starts - row * stride, ends - row * stride)


def touching_pairs(runs: Runs, cols: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Pairs (above, below) of run indices in adjacent rows that share a column.

    Runs in one row are disjoint and sorted, so the runs of the row above
    that touch run b are one contiguous index range, found by binary search
    on keys row * (cols + 1) + col that order all runs of the image.

    >>> r = find_runs(np.array([[1, 0, 1], [1, 1, 1]], bool))
    >>> [a.tolist() for a in touching_pairs(r, 3)]
    [[0, 1], [2, 2]]
    """
    stride = cols + 1
    key_start = runs.row * stride + runs.start_col
    key_end = runs.row * stride + runs.end_col
    above = (runs.row - 1) * stride
    # Touching: above.start < b.end and b.start < above.end (ends exclusive).
    lo = np.searchsorted(key_end, above + runs.start_col, side="right")
    hi = np.searchsorted(key_start, above + runs.end_col, side="left")
    counts = np.maximum(hi - lo, 0)
    total = int(counts.sum())
    below = np.repeat(np.arange(runs.row.shape[0]), counts)
    offsets = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    return np.repeat(lo, counts) + offsets, below


def resolve_equivalences(
    n_labels: int, first: NDArray[np.int64], second: NDArray[np.int64]
) -> NDArray[np.int64]:
    """The root (smallest equivalent label) of each of labels 0..n_labels-1.

    Union-find in rounds: every pair whose roots differ hooks the larger root
    under the smaller one, then pointer jumping flattens the trees. Hooking
    only roots under smaller labels can never make a cycle.

    >>> resolve_equivalences(5, np.array([3, 1]), np.array([4, 3])).tolist()
    [0, 1, 2, 1, 1]
    """
    parent = np.arange(n_labels, dtype=np.int64)
    while True:
        root_a, root_b = parent[first], parent[second]
        differ = root_a != root_b
        if not differ.any():
            return parent
        root_a, root_b = root_a[differ], root_b[differ]
        np.minimum.at(parent, np.maximum(root_a, root_b), np.minimum(root_a, root_b))
        while True:
            jumped = parent[parent]
            if np.array_equal(jumped, parent):
                break
            parent = jumped


def label_numpy(mask: ObjectMask) -> Components:
    """The lab's two raster scans over runs, in numpy (see the module docstring).

    >>> c = label_numpy(np.array([[1, 0, 1], [1, 1, 1]], bool))
    >>> c.labels.tolist(), c.bbox_rc.tolist()
    ([[1, 0, 1], [1, 1, 1]], [[0, 0, 1, 2]])
    """
    rows, cols = mask.shape
    if rows == 0 or cols == 0:
        return _empty(mask.shape)
    runs = find_runs(mask)
    n_runs = runs.row.shape[0]
    if n_runs == 0:
        return _empty(mask.shape)
    # Scan one: a provisional label per run, and the equivalence table.
    above, below = touching_pairs(runs, cols)
    root = resolve_equivalences(n_runs, above, below)
    # A root is its component's first run in raster order, so numbering roots
    # in order numbers objects by their first pixel.
    is_root = root == np.arange(n_runs)
    label_of_root = np.cumsum(is_root)
    label_of_run = label_of_root[root]
    n = int(label_of_root[-1])

    length = runs.length
    # Scan two, only over object pixels: pixel i of run k sits at
    # flat index row*cols + start + i.
    run_first = np.cumsum(length) - length
    flat_start = runs.row * cols + runs.start_col
    object_px = int(length.sum())
    where = np.arange(object_px) + np.repeat(flat_start - run_first, length)
    labels = np.zeros(rows * cols, np.int32)
    labels[where] = np.repeat(label_of_run.astype(np.int32), length)

    # Moments from the runs: a run of length L at row r over cols s..e-1
    # adds L to m00, L*r to m10 and L*(s+e-1)/2 to m01.
    idx = label_of_run - 1
    area = np.bincount(idx, weights=length, minlength=n)
    sum_row = np.bincount(idx, weights=length * runs.row, minlength=n)
    sum_col = np.bincount(idx, weights=length * (runs.start_col + runs.end_col - 1) / 2, minlength=n)
    centroid_rc = np.stack([sum_row / area, sum_col / area], axis=1)
    r0 = runs.row[is_root]
    r1 = np.zeros(n, np.int64)
    np.maximum.at(r1, idx, runs.row)
    c0 = np.full(n, cols, np.int64)
    np.minimum.at(c0, idx, runs.start_col)
    c1 = np.zeros(n, np.int64)
    np.maximum.at(c1, idx, runs.end_col - 1)
    bbox = np.stack([r0, c0, r1, c1], axis=1).astype(np.int32)
    return Components(labels.reshape(rows, cols), area.astype(np.int64), centroid_rc, bbox)


def _empty(shape: tuple[int, ...]) -> Components:
    return Components(
        np.zeros(shape, np.int32),
        np.zeros(0, np.int64),
        np.zeros((0, 2), np.float64),
        np.zeros((0, 4), np.int32),
    )


def same_partition(labels_a: LabelImage, labels_b: LabelImage) -> bool:
    """True when two label images group the pixels the same way, whatever the numbers.

    >>> same_partition(np.array([[1, 0, 2]]), np.array([[5, 0, 3]]))
    True
    >>> same_partition(np.array([[1, 0, 2]]), np.array([[1, 0, 1]]))
    False
    """
    if labels_a.shape != labels_b.shape:
        return False
    obj_a, obj_b = labels_a != 0, labels_b != 0
    if not np.array_equal(obj_a, obj_b):
        return False
    a = labels_a[obj_a].astype(np.int64)
    b = labels_b[obj_b].astype(np.int64)
    if a.size == 0:
        return True
    pairs = np.unique(a * (int(b.max()) + 1) + b)
    return pairs.size == np.unique(a).size == np.unique(b).size


def replace_components(
    components: Components, kept_pixels: dict[int, ObjectMask]
) -> tuple[Components, set[int]]:
    """The components with some of them cut down: each changed one becomes the 4-connected pieces left.

    `kept_pixels[i]` is, over component i's bounding box, the pixels of it that
    stay (a subset of its own: pixels are only taken away, so no piece can meet
    another component). Its first piece keeps label i + 1, further pieces take new
    labels after the last; a component with nothing left is removed, the last
    component taking its label. Only the changed boxes are labeled again, not the
    whole image, so label numbers are no longer in raster order. Returns the new
    components and the indices (label - 1) whose component is new or moved.

    >>> c = label_components(np.array([[1, 1, 1, 0, 1]], bool))
    >>> cut, changed = replace_components(c, {0: np.array([[True, False, True]])})
    >>> cut.labels.tolist(), cut.area_px.tolist(), cut.centroid_rc.tolist(), sorted(changed)
    ([[1, 0, 3, 0, 2]], [1, 1, 1], [[0.0, 0.0], [0.0, 4.0], [0.0, 2.0]], [0, 2])
    >>> replace_components(c, {0: np.zeros((1, 3), bool)})[0].labels.tolist()
    [[0, 0, 0, 0, 1]]
    """
    labels = components.labels.copy()
    area, centroid, bbox = [components.area_px.copy()], [components.centroid_rc.copy()], [components.bbox_rc.copy()]
    count = components.count  # components so far, with the new pieces appended
    changed: set[int] = set()
    emptied: list[int] = []
    for i, kept in kept_pixels.items():
        r0, c0, r1, c1 = components.bbox_rc[i].tolist()
        region = labels[r0 : r1 + 1, c0 : c1 + 1]
        n, pieces, stats, centres = cv2.connectedComponentsWithStats(
            np.ascontiguousarray(kept).view(np.uint8), connectivity=4, ltype=cv2.CV_32S)
        old = region == i + 1
        if n == 1:
            region[old] = 0
            emptied.append(i)
            continue
        # Piece k's new label, for all pieces in one pass over the box: the first keeps i + 1.
        new_labels = np.array([0, i + 1, *range(count + 1, count + n - 1)], np.int32)
        np.copyto(region, new_labels[i32(pieces)], where=old)
        top, left = stats[1:, cv2.CC_STAT_TOP] + r0, stats[1:, cv2.CC_STAT_LEFT] + c0
        boxes = np.stack([top, left, top + stats[1:, cv2.CC_STAT_HEIGHT] - 1,
                          left + stats[1:, cv2.CC_STAT_WIDTH] - 1], axis=1).astype(np.int32)
        centre_rc = centres[1:, ::-1] + (r0, c0)
        areas = stats[1:, cv2.CC_STAT_AREA].astype(np.int64)
        area[0][i], centroid[0][i], bbox[0][i] = areas[0], centre_rc[0], boxes[0]
        area.append(areas[1:])
        centroid.append(centre_rc[1:])
        bbox.append(boxes[1:])
        changed.update(new_labels[1:].tolist())
        count += n - 2
    area_px = np.concatenate(area)
    centroid_rc = np.concatenate(centroid).reshape(-1, 2)
    bbox_rc = np.concatenate(bbox).reshape(-1, 4)
    changed = {label - 1 for label in changed}
    # Fill each emptied label with the last component (highest emptied first, so a moved
    # component is never one that is still to be removed).
    keep = np.ones(area_px.size, bool)
    last = area_px.size - 1
    for i in sorted(emptied, reverse=True):
        while not keep[last]:
            last -= 1
        changed.discard(last)
        if i != last:
            lr0, lc0, lr1, lc1 = bbox_rc[last].tolist()
            region = labels[lr0 : lr1 + 1, lc0 : lc1 + 1]
            region[region == last + 1] = i + 1
            area_px[i], centroid_rc[i], bbox_rc[i] = area_px[last], centroid_rc[last], bbox_rc[last]
            changed.add(i)
        keep[last] = False
        last -= 1
    return Components(labels, area_px[keep], centroid_rc[keep], bbox_rc[keep]    ), changed
