"""The Vision pane's noise threshold (lab 5's minimum object area): typed, or stepped with + and -.

Plain functions, so they are tested without a running app.
"""

from __future__ import annotations

MIN_AREA_STEP = 1.5  # + and - multiply / divide the noise threshold by this


def parse_min_area(text: str) -> int | None:
    """The noise threshold typed in the field: a pixel count >= 1, or "auto" (None).

    >>> parse_min_area(" 250 "), parse_min_area("auto"), parse_min_area("")
    (250, None, None)
    >>> parse_min_area("-3")
    Traceback (most recent call last):
    ...
    ValueError: noise threshold: '-3' is not a pixel count >= 1 (or auto)
    """
    text = text.strip().lower()
    if text in ("", "auto", "a"):
        return None
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise ValueError(f"noise threshold: '{text}' is not a pixel count >= 1 (or auto)")
    return value


def stepped_min_area(current: int, up: bool) -> int:
    """The next noise threshold for + (up) or - (down): a factor of 1.5, at least 1 px apart.

    >>> stepped_min_area(100, True), stepped_min_area(100, False), stepped_min_area(1, False)
    (150, 66, 1)
    """
    value = int(current * MIN_AREA_STEP) if up else int(current / MIN_AREA_STEP)
    if up:
        value = max(value, current + 1)
    return max(1, value)


def noise_line(noise_count: int, min_area_px: int, auto: bool) -> str:
    """The status line of the noise filter, in the lab's words.

    >>> noise_line(179, 157, True), noise_line(1, 40, False)
    ('noise threshold 157 px (auto): 179 specks removed', 'noise threshold 40 px: 1 speck removed')
    """
    specks = "speck" if noise_count == 1 else "specks"
    return f"noise threshold {min_area_px} px{' (auto)' if auto else ''}: {noise_count} {specks} removed"
