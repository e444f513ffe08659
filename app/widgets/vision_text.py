"""Text drawings for the Vision pane: the histogram with its threshold, the labeling walk-through.

Pure functions from vision results to rich `Text`, so they are tested
without an app.
"""

from __future__ import annotations

import math

import numpy as np
from rich.text import Text

from vision.colors import palette_color
from vision.teaching import LabelingTrace

_EIGHTHS = " ▁▂▃▄▅▆▇█"


def histogram_text(hist: np.ndarray, threshold: int | None, width: int, height: int) -> Text:
    """A bar chart of a 256-bin histogram, `width` columns by `height` rows, threshold in red.

    Bars are on a log scale (a white board's peak would flatten everything
    else); the column holding the threshold is red, objects (z <= t) are drawn
    dark and the background light. The last line is the axis.

    >>> h = np.zeros(256, np.int64); h[20] = 100; h[230] = 10_000
    >>> lines = histogram_text(h, 128, 32, 2).plain.splitlines()
    >>> [line.rstrip() for line in lines]
    ['                │           █', '  █             │           █', '0             t=128          255']
    """
    width = max(8, width)
    height = max(1, height)
    counts = np.add.reduceat(np.asarray(hist, np.float64), np.linspace(0, 256, width, endpoint=False).astype(int))
    levels = np.log1p(counts)
    top = levels.max() if levels.size else 0.0
    eighths = np.zeros(width, int) if top <= 0 else np.round(levels / top * height * 8).astype(int)
    t_col = None if threshold is None else min(width - 1, int(threshold * width / 256))
    text = Text()
    for line in range(height):
        floor = (height - 1 - line) * 8  # eighths below this line
        for col in range(width):
            fill = int(np.clip(eighths[col] - floor, 0, 8))
            start = int(col * 256 / width)
            if fill == 0 and col == t_col:
                text.append("│", "bold red")
                continue
            style = "bold red" if col == t_col else ("grey50" if threshold is not None and start <= threshold else "white")
            text.append(_EIGHTHS[fill], style)
        text.append("\n")
    axis = [" "] * width
    label = "t=?" if threshold is None else f"t={threshold}"
    for i, ch in enumerate("0"):
        axis[i] = ch
    for i, ch in enumerate("255"):
        axis[width - 3 + i] = ch
    if t_col is not None:
        start = min(max(2, t_col - len(label) // 2), width - 4 - len(label))
        for i, ch in enumerate(label):
            axis[start + i] = ch
    text.append("".join(axis), "dim")
    return text


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _bgr_style(bgr: tuple[int, int, int]) -> str:
    return f"rgb({bgr[2]},{bgr[1]},{bgr[0]})"


def _label_grid(labels: np.ndarray, marks: set[tuple[int, int]], colour_of) -> Text:
    out = Text()
    for r in range(labels.shape[0]):
        for c in range(labels.shape[1]):
            k = int(labels[r, c])
            if k == 0:
                out.append(" ·", "dim")
                continue
            cell = f"{k:2d}" if k < 100 else "++"
            style = colour_of(k) + (" reverse" if (r, c) in marks else "")
            out.append(cell, style)
        out.append("\n")
    return out


def walkthrough_text(trace: LabelingTrace, max_equivalences: int = 12) -> Text:
    """The manual's figures 5.3 and 5.4 for a crop: first scan, equivalences, second scan.

    Each provisional label has its own colour in the first scan; a reversed
    cell is where an equivalence was noted. In the second scan every pixel
    bears its root label.

    >>> t = walkthrough_text(__import__("vision").labeling_walkthrough(np.array([[1, 0, 1], [1, 1, 1]], bool)))
    >>> print(t.plain.splitlines()[2])
     1 · 2     1 · 1
    """
    r0, c0 = trace.origin_rc
    rows, cols = trace.first_pass.shape
    text = Text()
    text.append(
        f"crop rows {r0}-{r0 + rows - 1}, cols {c0}-{c0 + cols - 1}: "
        f"{trace.provisional_count} labels, {len(trace.equivalences)} equivalences, "
        f"{_count(len(set(trace.root_of[1:].tolist())), 'object')}\n",
        "bold",
    )
    first = _label_grid(
        trace.first_pass,
        {(e.row, e.col) for e in trace.equivalences},
        lambda k: _bgr_style(palette_color(k - 1)),
    )
    second = _label_grid(trace.second_pass, set(), lambda k: _bgr_style(palette_color(k - 1)))
    first_lines = first.split("\n")
    second_lines = second.split("\n")
    heading = "after scan one".ljust(2 * cols) + "    " + "after scan two"
    text.append(heading + "\n", "underline")
    for a, b in zip(first_lines[:rows], second_lines[:rows], strict=True):
        text.append_text(a)
        text.append("    ")
        text.append_text(b)
        text.append("\n")
    text.append("equivalences noted in scan one (row, col in the crop):\n", "underline")
    if not trace.equivalences:
        text.append("  none: every object got one label in scan one\n", "dim")
    for e in trace.equivalences[:max_equivalences]:
        text.append(
            f"  ({e.row:2d}, {e.col:2d}) left {e.left}, above {e.above}: "
            f"label {e.merged} joins {e.kept}\n"
        )
    hidden = len(trace.equivalences) - max_equivalences
    if hidden > 0:
        text.append(f"  ... and {hidden} more\n", "dim")
    if trace.provisional_count:
        pairs = ", ".join(f"{k}->{int(trace.root_of[k])}" for k in range(1, trace.provisional_count + 1)
                          if int(trace.root_of[k]) != k)
        text.append(f"label table: {pairs or 'no label changes'}\n")
    return text


def crop_around(center_rc: tuple[float, float], shape: tuple[int, ...], rows: int = 20,
                cols: int = 24, above: int | None = None) -> tuple[int, int, int, int]:
    """An inclusive crop (r0, c0, r1, c1) of rows x cols inside the image, around a pixel.

    `above` rows are taken above the pixel (default: half), the rest below.

    >>> crop_around((5, 5), (480, 640)), crop_around((479, 639), (480, 640), above=4)
    ((0, 0, 19, 23), (460, 616, 479, 639))
    """
    rows = min(rows, shape[0])
    cols = min(cols, shape[1])
    above = rows // 2 if above is None else above
    r0 = int(math.floor(center_rc[0])) - above
    c0 = int(math.floor(center_rc[1])) - cols // 2
    r0 = min(max(0, r0), shape[0] - rows)
    c0 = min(max(0, c0), shape[1] - cols)
    return (r0, c0, r0 + rows - 1, c0 + cols - 1)
