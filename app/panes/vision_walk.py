"""The Vision pane's labeling walk-through: which crop to show first, its size, moving it.

Plain functions (no textual), so they are tested without a running app.
"""

from __future__ import annotations

from app.widgets.vision_text import crop_around
from vision.pipeline import VisionResult
from vision.teaching import MAX_CROP_PX

MIN_CROP_COLS, MAX_CROP_COLS = 10, 40
GAP_COLS = 4  # between the two scans


def crop_size(width_cells: int) -> tuple[int, int]:
    """Crop (rows, cols) for a walk-through `width_cells` wide: two scans of 2 cells a pixel side by side.

    >>> crop_size(78), crop_size(158), crop_size(38)
    ((16, 18), (36, 38), (10, 10))
    """
    cols = max(MIN_CROP_COLS, min(MAX_CROP_COLS, (width_cells - GAP_COLS - 2) // 4))
    rows = max(MIN_CROP_COLS, min(cols - 2, MAX_CROP_PX // cols))
    return rows, cols


def best_crop(result: VisionResult, rows: int, cols: int) -> tuple[int, int, int, int]:
    """The crop that shows the algorithm at work: the most equivalences, among crops around
    the objects (through each one's peg hole and edges); the frame's middle when there are none."""
    shape = result.gray.shape
    candidates = []
    for obj in result.objects[:6]:
        r, c = obj.centroid_rc
        for dr in (-rows // 2, 0, rows // 2):
            for dc in (-cols // 2, 0, cols // 2):
                candidates.append(crop_around((r + dr, c + dc), shape, rows, cols, above=rows // 4))
    if not candidates:
        return crop_around((shape[0] / 2, shape[1] / 2), shape, rows, cols)
    return max(candidates, key=lambda crop: len(result.walkthrough(crop).equivalences))


def moved_crop(crop: tuple[int, int, int, int], d_rows: int, d_cols: int,
               shape: tuple[int, ...]) -> tuple[int, int, int, int]:
    """The crop moved by (d_rows, d_cols) pixels, kept inside the image.

    >>> moved_crop((0, 0, 15, 17), 4, -8, (480, 640)), moved_crop((470, 630, 479, 639), 5, 5, (480, 640))
    ((4, 0, 19, 17), (470, 630, 479, 639))
    """
    r0, c0, r1, c1 = crop
    rows, cols = r1 - r0 + 1, c1 - c0 + 1
    r0 = min(max(0, r0 + d_rows), shape[0] - rows)
    c0 = min(max(0, c0 + d_cols), shape[1] - cols)
    return (r0, c0, r0 + rows - 1, c0 + cols - 1)
