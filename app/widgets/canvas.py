"""A Braille-dot canvas: 2 x 4 dots a terminal cell, for drawing lines in text."""

from __future__ import annotations

from rich.control import strip_control_codes
from rich.text import Span, Text

# Bit of each dot (col, row) inside a cell, per the Unicode Braille block.
_DOT_BITS = ((0x01, 0x02, 0x04, 0x40), (0x08, 0x10, 0x20, 0x80))


class BrailleCanvas:
    """Dots addressed as (x, y) with y down; each cell keeps the last colour drawn."""

    def __init__(self, cols: int, rows: int) -> None:
        self.cols = max(1, cols)
        self.rows = max(1, rows)
        self.width = self.cols * 2
        self.height = self.rows * 4
        self._bits = [[0] * self.cols for _ in range(self.rows)]
        self._styles: list[list[str | None]] = [[None] * self.cols for _ in range(self.rows)]
        self._labels: dict[tuple[int, int], tuple[str, str]] = {}

    def dot(self, x: float, y: float, style: str) -> None:
        xi, yi = int(round(x)), int(round(y))
        if 0 <= xi < self.width and 0 <= yi < self.height:
            row, col = yi // 4, xi // 2
            self._bits[row][col] |= _DOT_BITS[xi % 2][yi % 4]
            self._styles[row][col] = style

    def line(self, x0: float, y0: float, x1: float, y1: float, style: str) -> None:
        steps = int(max(abs(x1 - x0), abs(y1 - y0))) + 1
        for i in range(steps + 1):
            t = i / steps
            self.dot(x0 + (x1 - x0) * t, y0 + (y1 - y0) * t, style)

    def rect(self, x0: float, y0: float, x1: float, y1: float, style: str, fill: bool = False) -> None:
        if fill:
            y = min(y0, y1)
            while y <= max(y0, y1):
                self.line(x0, y, x1, y, style)
                y += 1
        else:
            self.line(x0, y0, x1, y0, style)
            self.line(x1, y0, x1, y1, style)
            self.line(x1, y1, x0, y1, style)
            self.line(x0, y1, x0, y0, style)

    def label(self, x: float, y: float, text: str, style: str) -> None:
        """Text at the cell holding dot (x, y); it replaces the dots there."""
        row, col = int(y) // 4, int(x) // 2
        for i, ch in enumerate(text):
            if 0 <= row < self.rows and 0 <= col + i < self.cols:
                self._labels[(row, col + i)] = (ch, style)

    def to_text(self) -> Text:
        # One string and its spans, as appending cell by cell made them (a span a styled cell):
        # the arm views redraw at every snapshot, and Text.append per cell was most of that.
        chars: list[str] = []
        spans: list[Span] = []
        labels = self._labels
        for row in range(self.rows):
            bits_row, styles_row = self._bits[row], self._styles[row]
            for col in range(self.cols):
                label = labels.get((row, col))
                if label is not None:
                    ch, style = strip_control_codes(label[0]), label[1]
                else:
                    bits = bits_row[col]
                    ch, style = (chr(0x2800 + bits) if bits else " "), styles_row[col]
                if style:  # a control character of a label leaves its span, empty, as append did
                    spans.append(Span(len(chars), len(chars) + len(ch), style))
                if ch:
                    chars.append(ch)
            if row < self.rows - 1:
                chars.append("\n")
        return Text("".join(chars), spans=spans)
