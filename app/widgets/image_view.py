"""An image in the terminal: half-block cells, two pixels a cell (▀: top in fg, bottom in bg),
or, finer where the terminal's font has them, Braille cells of 2 x 4 dots.

The image is scaled to fit the widget (aspect kept, as large as fits) with
OpenCV's area averaging, and turned into one rich `Strip` per terminal row;
runs of equal cells share a segment and styles are cached, so four
640x480 views redraw well inside a 10 Hz frame period. The strips are built
only when the widget is drawn: a view on a hidden tab costs nothing.

A click posts `ImageView.Clicked` with the pixel (row, col) of the full
image under the cell's centre (`cell_to_pixel`) and the mouse button (1 left,
2 middle, 3 right). Two pixels can be marked: the last click (╋, magenta) and
the keyboard cursor (╬, yellow), which the Vision pane moves with the arrows.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from rich.color import Color
from rich.segment import Segment
from rich.style import Style
from textual import events
from textual.message import Message
from textual.strip import Strip
from textual.widget import Widget

HALF_BLOCK = "▀"
_STYLE_CACHE_LIMIT = 50_000
_styles: dict[tuple[int, ...], Style] = {}
MARKER_STYLE = Style(color="rgb(255,0,255)", bgcolor="rgb(0,0,0)", bold=True)
CURSOR_STYLE = Style(color="rgb(255,255,0)", bgcolor="rgb(0,0,0)", bold=True)
MARKER_GLYPH, CURSOR_GLYPH = "╋", "╬"
LEFT_BUTTON, RIGHT_BUTTON = 1, 3  # Textual's numbering of a Click's button


@dataclass(frozen=True)
class Fit:
    """Where the scaled image sits in the widget: cells (x0, y0), size in cells and pixels.

    `rows_px`, `cols_px` are the full image's size; the drawn image is
    `width` cells by `height_px` half-cell pixels (height_px / 2 cells).
    """

    x0: int
    y0: int
    width: int
    height_px: int
    rows_px: int
    cols_px: int

    @property
    def height(self) -> int:
        return (self.height_px + 1) // 2


def fit_image(rows_px: int, cols_px: int, cells_w: int, cells_h: int) -> Fit | None:
    """The largest scaled copy of a rows x cols image that fits cells_w x cells_h cells.

    A cell is one pixel wide and two pixels tall, so a 640x480 image in 40x15
    cells is 40 x 30 pixels: exactly 4:3.

    >>> fit_image(480, 640, 40, 20)
    Fit(x0=0, y0=2, width=40, height_px=30, rows_px=480, cols_px=640)
    >>> fit_image(480, 640, 0, 10) is None
    True
    """
    if rows_px <= 0 or cols_px <= 0 or cells_w <= 0 or cells_h <= 0:
        return None
    scale = min(cells_w / cols_px, 2 * cells_h / rows_px)
    width = max(1, min(cells_w, round(cols_px * scale)))
    height_px = max(1, min(2 * cells_h, round(rows_px * scale)))
    height = (height_px + 1) // 2
    return Fit((cells_w - width) // 2, (cells_h - height) // 2, width, height_px, rows_px, cols_px)


def cell_to_pixel(fit: Fit, x: int, y: int) -> tuple[int, int] | None:
    """The full-image pixel (row, col) under the centre of cell (x, y); None off the image.

    The centre of a cell is the boundary between its two half-cell pixels.

    >>> fit = fit_image(480, 640, 40, 15)
    >>> cell_to_pixel(fit, 0, 0), cell_to_pixel(fit, 39, 14), cell_to_pixel(fit, 40, 0)
    ((16, 8), (464, 632), None)
    """
    cx, cy = x - fit.x0, y - fit.y0
    if not (0 <= cx < fit.width and 0 <= cy < fit.height):
        return None
    col = int((cx + 0.5) * fit.cols_px / fit.width)
    row = int(min(2 * cy + 1, fit.height_px) * fit.rows_px / fit.height_px)
    return min(row, fit.rows_px - 1), min(col, fit.cols_px - 1)


def pixel_to_cell(fit: Fit, row: float, col: float) -> tuple[int, int]:
    """The cell (x, y) that shows full-image pixel (row, col).

    >>> fit = fit_image(480, 640, 40, 15)
    >>> pixel_to_cell(fit, 16, 8), pixel_to_cell(fit, 479, 639)
    ((0, 0), (39, 14))
    """
    cx = int(col * fit.width / fit.cols_px)
    cy = int(row * fit.height_px / fit.rows_px) // 2
    return fit.x0 + min(cx, fit.width - 1), fit.y0 + min(cy, fit.height - 1)


def _style(key: tuple[int, ...]) -> Style:
    style = _styles.get(key)
    if style is None:
        if len(_styles) > _STYLE_CACHE_LIMIT:
            _styles.clear()
        style = Style(
            color=Color.from_rgb(key[0], key[1], key[2]),
            bgcolor=Color.from_rgb(key[3], key[4], key[5]),
        )
        _styles[key] = style
    return style


def half_block_strips(image: np.ndarray, fit: Fit, total_width: int) -> list[Strip]:
    """One strip per cell row of the widget: the image scaled to `fit`, padded to the width.

    `image` is BGR (rows, cols, 3) or grey (rows, cols), uint8.

    >>> img = np.zeros((4, 4, 3), np.uint8); img[:2] = 255  # white top half, black bottom
    >>> strips = half_block_strips(img, fit_image(4, 4, 6, 2), 6)
    >>> [s.cell_length for s in strips], strips[0].text
    ([6, 6], ' ▀▀▀▀ ')
    """
    small = cv2.resize(image, (fit.width, fit.height_px), interpolation=cv2.INTER_AREA)
    if small.ndim == 2:
        small = np.repeat(small[:, :, None], 3, axis=2)
    elif small.shape[2] == 4:
        small = small[:, :, :3]
    # BGR -> RGB, and 64 levels a channel: neighbours in noise share styles.
    rgb = (small[:, :, ::-1] & 0xFC).astype(np.uint8)
    if fit.height_px % 2:
        rgb = np.concatenate([rgb, rgb[-1:]], axis=0)
    pairs = np.concatenate([rgb[0::2], rgb[1::2]], axis=2).tolist()  # (cells_h, w, 6)
    blank = Segment(" " * total_width)
    left = Segment(" " * fit.x0) if fit.x0 else None
    right_w = total_width - fit.x0 - fit.width
    right = Segment(" " * right_w) if right_w > 0 else None
    strips = [Strip([blank], total_width)] * fit.y0
    for row in pairs:
        segments = [left] if left else []
        run_key = tuple(row[0])
        run = 0
        for cell in row:
            key = tuple(cell)
            if key == run_key:
                run += 1
                continue
            segments.append(Segment(HALF_BLOCK * run, _style(run_key)))
            run_key, run = key, 1
        segments.append(Segment(HALF_BLOCK * run, _style(run_key)))
        if right:
            segments.append(right)
        strips.append(Strip(segments, total_width))
    return strips


# Bit of each Braille dot (row 0..3, col 0..1) in a cell, per the Unicode Braille block.
_BRAILLE_BITS = np.array([[0x01, 0x08], [0x02, 0x10], [0x04, 0x20], [0x40, 0x80]], dtype=np.int64)


def braille_strips(image: np.ndarray, fit: Fit, total_width: int) -> list[Strip]:
    """Like `half_block_strips`, at four times the detail: 2 x 4 dots a cell.

    Each cell splits its eight dots by brightness: the brighter ones are drawn
    as Braille dots in their mean colour, the rest is the background in theirs.
    Sharp edges (the thresholded and labeled views) come out much finer.

    >>> img = np.zeros((8, 4), np.uint8); img[:, 0::2] = 255  # every other column white
    >>> strips = braille_strips(img, fit_image(8, 4, 2, 2), 2)
    >>> strips[0].text   # the left column of dots lit in each cell
    '⡇⡇'
    """
    rows_dots, cols_dots = 2 * fit.height_px, 2 * fit.width
    small = cv2.resize(image, (cols_dots, rows_dots), interpolation=cv2.INTER_AREA)
    if small.ndim == 2:
        small = np.repeat(small[:, :, None], 3, axis=2)
    elif small.shape[2] == 4:
        small = small[:, :, :3]
    cells_h = (rows_dots + 3) // 4
    if rows_dots % 4:
        small = np.concatenate([small, np.repeat(small[-1:], 4 - rows_dots % 4, axis=0)], axis=0)
    rgb = small[:, :, ::-1].astype(np.float32)
    blocks = rgb.reshape(cells_h, 4, fit.width, 2, 3).transpose(0, 2, 1, 3, 4)  # (h, w, 4, 2, 3)
    lum = blocks.mean(axis=4)
    lit = lum > lum.mean(axis=(2, 3), keepdims=True)
    bits = (lit * _BRAILLE_BITS).sum(axis=(2, 3))
    n_lit = lit.sum(axis=(2, 3))[..., None]
    total = blocks.sum(axis=(2, 3))
    lit_sum = (blocks * lit[..., None]).sum(axis=(2, 3))
    fg = np.where(n_lit > 0, lit_sum / np.maximum(n_lit, 1), 0)
    bg = np.where(n_lit < 8, (total - lit_sum) / np.maximum(8 - n_lit, 1), fg)
    colours = (np.concatenate([fg, bg], axis=2).astype(np.uint8) & 0xFC).tolist()
    chars = bits.tolist()
    blank = Segment(" " * total_width)
    left = Segment(" " * fit.x0) if fit.x0 else None
    right_w = total_width - fit.x0 - fit.width
    right = Segment(" " * right_w) if right_w > 0 else None
    strips = [Strip([blank], total_width)] * fit.y0
    for char_row, colour_row in zip(chars, colours, strict=True):
        segments = [left] if left else []
        for bits_cell, colour in zip(char_row, colour_row, strict=True):
            segments.append(Segment(chr(0x2800 + bits_cell), _style(tuple(colour))))
        if right:
            segments.append(right)
        strips.append(Strip(segments, total_width))
    return strips


class ImageView(Widget):
    """One of the lab's windows: an image, drawn in half blocks, that reports clicks."""

    @dataclass
    class Clicked(Message):
        view: str
        row: int
        col: int
        button: int = LEFT_BUTTON  # 1 left, 2 middle, 3 right

    def __init__(self, view: str, title: str, **kwargs) -> None:
        super().__init__(**kwargs)
        self.view = view
        self.border_title = title
        self.image: np.ndarray | None = None
        self.placeholder = "no image"
        self._strips: list[Strip] | None = None
        self._fit: Fit | None = None
        self.renders = 0  # how many times the strips were built (a test and bench figure)
        self.marker_rc: tuple[int, int] | None = None  # a pixel marked with a cross (the last click)
        self.cursor_rc: tuple[int, int] | None = None  # the keyboard cursor (None: hidden)
        self.fine = False  # Braille dots (finer) instead of half blocks

    def set_fine(self, fine: bool) -> None:
        self.fine = fine
        self._strips = None
        self.refresh()

    def set_image(self, image: np.ndarray | None) -> None:
        self.image = image
        self._strips = None
        self.refresh()

    def set_marker(self, marker_rc: tuple[int, int] | None) -> None:
        self.marker_rc = marker_rc
        self.refresh()

    def set_cursor(self, cursor_rc: tuple[int, int] | None) -> None:
        self.cursor_rc = cursor_rc
        self.refresh()

    def cell_size_px(self) -> tuple[float, float] | None:
        """How many image pixels one cell shows (rows, cols): a cursor step of one cell."""
        fit = self.fit
        if fit is None:
            return None
        return (2 * fit.rows_px / fit.height_px, fit.cols_px / fit.width)

    def on_resize(self, event: events.Resize) -> None:
        self._strips = None

    @property
    def fit(self) -> Fit | None:
        if self.image is None:
            return None
        return fit_image(self.image.shape[0], self.image.shape[1], self.size.width, self.size.height)

    def build_strips(self) -> list[Strip]:
        width, height = self.size.width, self.size.height
        fit = self.fit
        self._fit = fit
        if self.image is None or fit is None:
            text = self.placeholder[:width].center(width)
            empty = Strip([Segment(" " * width)], width)
            strips = [empty] * height
            if height:
                strips[height // 2] = Strip([Segment(text, Style(dim=True))], width)
            return strips
        self.renders += 1
        if self.fine:
            return braille_strips(self.image, fit, width)
        return half_block_strips(self.image, fit, width)

    def render_line(self, y: int) -> Strip:
        if self._strips is None:
            self._strips = self.build_strips()
        if not 0 <= y < len(self._strips):
            return Strip.blank(self.size.width)
        strip = self._strips[y]
        fit = self._fit
        if fit is None:
            return strip
        # The cursor is drawn last: over the click's cross when both are on one cell.
        for mark_rc, glyph, style in ((self.marker_rc, MARKER_GLYPH, MARKER_STYLE),
                                      (self.cursor_rc, CURSOR_GLYPH, CURSOR_STYLE)):
            if mark_rc is None:
                continue
            mx, my = pixel_to_cell(fit, *mark_rc)
            if my == y:
                mark = Strip([Segment(glyph, style)], 1)
                strip = Strip.join([strip.crop(0, mx), mark, strip.crop(mx + 1, strip.cell_length)])
        return strip

    def on_click(self, event: events.Click) -> None:
        fit = self.fit
        offset = event.get_content_offset(self)  # inside the border
        if fit is None or offset is None:
            return
        pixel = cell_to_pixel(fit, offset.x, offset.y)
        if pixel is not None:
            self.post_message(self.Clicked(self.view, *pixel, button=event.button))
