"""A unique colour per object, stable from frame to frame while the object stays put.

Colours come from a fixed sequence (hues a golden angle apart, never pale, so
an object never looks like the white background). Each frame's objects are
matched to the previous frame's by nearest centroid; a matched object keeps
its colour, a new one takes the next colour of the sequence.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

# How far (pixels) a centroid may move between frames and still be "the same
# object": sensor noise moves a block's centroid by well under a pixel.
MAX_SHIFT_PX = 12.0
_GOLDEN_DEG = 137.508


def palette_color(index: int) -> tuple[int, int, int]:
    """The index-th colour of the sequence as (blue, green, red).

    >>> palette_color(0)
    (0, 0, 230)
    """
    hue = (index * _GOLDEN_DEG % 360.0) / 360.0
    saturation = 1.0 if index % 2 == 0 else 0.75
    value = 0.9 if index % 3 != 2 else 0.65
    r, g, b = colorsys.hsv_to_rgb(hue, saturation, value)
    return (round(b * 255), round(g * 255), round(r * 255))


@dataclass(frozen=True)
class ColorMemory:
    """What colour assignment remembers of the last frame: centroids and colour indices."""

    centroids_rc: tuple[tuple[float, float], ...] = ()
    color_index: tuple[int, ...] = ()
    next_index: int = 0


def assign_colors(
    centroids_rc: NDArray[np.float64],
    memory: ColorMemory | None = None,
    max_shift_px: float = MAX_SHIFT_PX,
) -> tuple[list[tuple[int, int, int]], ColorMemory]:
    """Colours for this frame's objects and the memory for the next frame.

    Greedy one-to-one matching, closest pairs first.

    >>> cols, mem = assign_colors(np.array([[10.0, 10.0], [50.0, 50.0]]))
    >>> cols2, _ = assign_colors(np.array([[50.5, 49.8], [10.2, 10.0]]), mem)
    >>> cols2 == cols[::-1]
    True
    """
    memory = memory or ColorMemory()
    centroids = np.asarray(centroids_rc, np.float64).reshape(-1, 2)
    n = centroids.shape[0]
    index = [-1] * n
    if n and memory.centroids_rc:
        old = np.asarray(memory.centroids_rc, np.float64)
        dist = np.hypot(*(centroids[:, None, :] - old[None, :, :]).transpose(2, 0, 1))
        used_old: set[int] = set()
        for flat in np.argsort(dist, axis=None).tolist():
            i, j = divmod(flat, old.shape[0])
            if dist[i, j] > max_shift_px:
                break
            if index[i] < 0 and j not in used_old:
                index[i] = memory.color_index[j]
                used_old.add(j)
    next_index = memory.next_index
    for i in range(n):
        if index[i] < 0:
            index[i] = next_index
            next_index += 1
    new_memory = ColorMemory(
        tuple((float(r), float(c)) for r, c in centroids), tuple(index), next_index
    )
    return [palette_color(k) for k in index], new_memory
