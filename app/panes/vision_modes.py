"""The Vision pane's modes as plain functions: the threshold mode, the objects filter, the dropped ones.

No textual here (the CLI's text uses `dropped_counts_text` too), so these are
tested without an app. The pane's keys that use them are in
app/panes/vision_filters.py.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

from vision.objects import DROP_REASONS, OBJECT_FILTERS, TOO_SMALL, DroppedObject
from vision.pipeline import THRESHOLD_MODES

# The dropped ones listed under the objects (largest first: the shadows and cables come
# before the pegboard holes); more would push the objects off a 40-line screen.
MAX_DROPPED_ROWS = 8
DROPPED_STYLE = "grey50"
THRESHOLD_NAMES = {"otsu": "global Otsu", "adaptive": "adaptive", "background": "background difference"}


def next_threshold_mode(mode: str, learned: bool) -> str:
    """The threshold mode after `mode`: otsu -> adaptive -> background (only once learned) -> otsu.

    >>> next_threshold_mode("otsu", False), next_threshold_mode("adaptive", False)
    ('adaptive', 'otsu')
    >>> next_threshold_mode("adaptive", True), next_threshold_mode("background", True)
    ('background', 'otsu')
    """
    modes = [m for m in THRESHOLD_MODES if m != "background" or learned]
    index = modes.index(mode) if mode in modes else -1
    return modes[(index + 1) % len(modes)]


def next_object_filter(objects: str) -> str:
    """The other objects filter: any <-> blocks.

    >>> next_object_filter("any"), next_object_filter("blocks")
    ('blocks', 'any')
    """
    index = OBJECT_FILTERS.index(objects) if objects in OBJECT_FILTERS else -1
    return OBJECT_FILTERS[(index + 1) % len(OBJECT_FILTERS)]


def dropped_counts_text(dropped: Sequence[DroppedObject]) -> str:
    """How many were dropped for each reason, in DROP_REASONS' order ("" for none).

    >>> d = [DroppedObject(1, 0, 900, (1.0, 1.0), (0, 0, 2, 2), "shadow")]
    >>> d += [DroppedObject(i, i, 5, (1.0, 1.0), (0, 0, 2, 2), "too small") for i in (2, 3)]
    >>> dropped_counts_text(d), dropped_counts_text([])
    ('2 too small, 1 shadow', '')
    """
    counts = Counter(d.reason for d in dropped)
    order = [r for r in DROP_REASONS if r in counts] + sorted(r for r in counts if r not in DROP_REASONS)
    return ", ".join(f"{counts[r]} {r}" for r in order)


def dropped_rows(dropped: Sequence[DroppedObject], limit: int = MAX_DROPPED_ROWS) -> list[tuple[str, ...]]:
    """The object table's rows for the dropped ones, greyed, with the reason in the world columns.

    The id column says "-" (a dropped one is no object to pick); past `limit`
    one row says how many more there are.

    >>> d = [DroppedObject(k, k, 100 - k, (10.0, 20.0), (0, 0, 2, 2), "too small") for k in (1, 2, 3)]
    >>> rows = dropped_rows(d, limit=2)
    >>> len(rows), rows[0][2], rows[0][5], rows[-1][2:]
    (3, '[grey50]    99[/]', '[grey50] too small[/]', ('[grey50]+1[/]', '', '', '[grey50] more dropped[/]', ''))
    """
    def grey(text: str) -> str:
        return f"[{DROPPED_STYLE}]{text}[/]" if text else ""

    rows = []
    for d in dropped[:limit]:
        r, c = d.centroid_rc
        rows.append(tuple(grey(t) for t in ("  -", " ░░" if d.label else " ▭▭", f"{d.area_px:6d}",
                                            f"{r:6.1f}", f"{c:6.1f}", f" {d.reason}", "")))
    if len(dropped) > limit:
        rows.append(("", "", grey(f"+{len(dropped) - limit}"), "", "", grey(" more dropped"), ""))
    return rows



def filter_drops(result) -> list[DroppedObject]:
    """A result's dropped ones but the noise (under the noise threshold: the noise count), largest
    first; a part too small for a block but over the noise threshold stays (a split block, say)."""
    return [d for d in result.dropped if d.reason != TOO_SMALL or d.area_px >= result.min_area_px]


def dropped_at(result, row: int, col: int) -> DroppedObject | None:
    """The dropped component under pixel (row, col): by its label, or for a part split off
    a component (label 0) by its box; None where there is none.

    >>> from vision.pipeline import VisionParams, analyze
    >>> import numpy as np
    >>> img = np.full((30, 30), 220, np.uint8); img[5:10, 5:10] = 10; img[20, 20] = 10
    >>> res = analyze(img, VisionParams(min_area_px=5))
    >>> dropped_at(res, 20, 20).reason, dropped_at(res, 25, 25)
    ('too small', None)
    """
    r0, c0, r1, c1 = result.roi_rc
    if not (r0 <= row <= r1 and c0 <= col <= c1):
        return None
    label = int(result.components.labels[row - r0, col - c0])
    if label:
        found = next((d for d in result.dropped if d.label == label), None)
        if found is not None:
            return found
    return next((d for d in result.dropped if not d.label
                 and d.bbox_rc[0] <= row <= d.bbox_rc[2] and d.bbox_rc[1] <= col <= d.bbox_rc[3]), None)


def needs_layout(old: str, new: str, width: int) -> bool:
    """Whether a height-auto text may change height: its line count changes, or a line may wrap.

    A layout of the whole screen costs far more than a frame (the camera updates
    these texts at 10 Hz), so the counts changing in place repaint only.

    >>> needs_layout("objects 3\\nROI on", "objects 4\\nROI on", 40), needs_layout("a", "a\\nb", 40)
    (False, True)
    >>> needs_layout("short", "x" * 41, 40)
    True
    """
    return old.count("\n") != new.count("\n") or max(map(len, new.splitlines() or [""])) > width


def dropped_text(dropped: DroppedObject | None, in_mask: bool) -> str:
    """What a click found where there is no object: a dropped one, noise or the background.

    >>> dropped_text(None, True), dropped_text(DroppedObject(1, 0, 900, (1.0, 1.0), (0, 0, 2, 2), "shadow"), True)
    ('noise (under the threshold)', 'dropped (shadow), 900 px')
    """
    if dropped is None:
        return "noise (under the threshold)" if in_mask else "background"
    return f"dropped ({dropped.reason}), {dropped.area_px} px"
