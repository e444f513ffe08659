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

Where the terminal can draw images (Kitty graphics or Sixel), the view draws
the full-size image through textual-image instead (app/widgets/pixel_view.py)
and the same mapping takes the pointer's place inside the cell.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cv2
import numpy as np
from rich.color import Color
from rich.segment import Segment
from rich.style import Style
from textual import events
from textual.message import Message
from textual.strip import Strip
from textual.timer import Timer
from textual.widget import Widget

from app.widgets import pixel_view

HALF_BLOCK = "▀"
_STYLE_CACHE_LIMIT = 50_000
_styles: dict[tuple[int, ...], Style] = {}
MARKER_STYLE = Style(color="rgb(255,0,255)", bgcolor="rgb(0,0,0)", bold=True)
CURSOR_STYLE = Style(color="rgb(255,255,0)", bgcolor="rgb(0,0,0)", bold=True)
MARKER_GLYPH, CURSOR_GLYPH = "╋", "╬"
LEFT_BUTTON, RIGHT_BUTTON = 1, 3  # Textual's numbering of a Click's button
# True pixels cost the library a PNG (Kitty) or Sixel encoding a frame and view (tens of ms):
# new frames reach the pixel layer this often at most; a click or cursor mark at once.
PIXEL_FRAME_PERIOD_S = 0.2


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


def fit_image(rows_px: int, cols_px: int, cells_w: int, cells_h: int,
              cell_px: tuple[int, int] | None = None) -> Fit | None:
    """The largest scaled copy of a rows x cols image that fits cells_w x cells_h cells.

    A text cell is one pixel wide and two pixels tall, so a 640x480 image in 40x15
    cells is 40 x 30 pixels: exactly 4:3. With true pixels, `cell_px` is the
    terminal's cell (width, height) in pixels and the image covers whole cells
    (`height_px` is then twice the cells, so the same mapping serves both):
    a 640x480 image in 64 x 24 cells of 10 x 20 px is drawn 1:1.

    >>> fit_image(480, 640, 40, 20)
    Fit(x0=0, y0=2, width=40, height_px=30, rows_px=480, cols_px=640)
    >>> fit_image(480, 640, 0, 10) is None
    True
    >>> fit_image(480, 640, 80, 24, cell_px=(10, 20))
    Fit(x0=8, y0=0, width=64, height_px=48, rows_px=480, cols_px=640)
    """
    if rows_px <= 0 or cols_px <= 0 or cells_w <= 0 or cells_h <= 0:
        return None
    if cell_px is not None:
        cell_w, cell_h = cell_px
        scale = min(cells_w * cell_w / cols_px, cells_h * cell_h / rows_px)  # screen px an image px
        width = max(1, min(cells_w, round(cols_px * scale / cell_w)))
        height = max(1, min(cells_h, round(rows_px * scale / cell_h)))
        return Fit((cells_w - width) // 2, (cells_h - height) // 2, width, 2 * height, rows_px, cols_px)
    scale = min(cells_w / cols_px, 2 * cells_h / rows_px)
    width = max(1, min(cells_w, round(cols_px * scale)))
    height_px = max(1, min(2 * cells_h, round(rows_px * scale)))
    height = (height_px + 1) // 2
    return Fit((cells_w - width) // 2, (cells_h - height) // 2, width, height_px, rows_px, cols_px)


def cell_to_pixel(fit: Fit, x: int, y: int, fx: float = 0.5, fy: float = 0.5) -> tuple[int, int] | None:
    """The full-image pixel (row, col) at (fx, fy) inside cell (x, y); None off the image.

    (fx, fy) run 0..1 from the cell's top-left corner. A terminal that reports
    cells only gives none: the cell's centre (the boundary between its two
    half-cell pixels). One that reports the pointer in pixels gives them,
    and with true pixels the click is the exact pixel under the pointer.

    >>> fit = fit_image(480, 640, 40, 15)
    >>> cell_to_pixel(fit, 0, 0), cell_to_pixel(fit, 39, 14), cell_to_pixel(fit, 40, 0)
    ((16, 8), (464, 632), None)
    >>> fit = fit_image(480, 640, 64, 24, cell_px=(10, 20))  # 1:1
    >>> cell_to_pixel(fit, 10, 5, 0.25, 0.5), cell_to_pixel(fit, 63, 23, 0.95, 0.975)
    ((110, 102), (479, 639))
    """
    cx, cy = x - fit.x0, y - fit.y0
    if not (0 <= cx < fit.width and 0 <= cy < fit.height):
        return None
    col = int((cx + fx) * fit.cols_px / fit.width)
    row = int(min(2 * (cy + fy), fit.height_px) * fit.rows_px / fit.height_px)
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
    """One of the lab's windows: an image, drawn in half blocks (or true pixels), that reports clicks.

    With true pixels (`set_pixels`; app/widgets/pixel_view.py) the image is
    drawn by the library's widget, a child placed on the fitted cells; the
    marks are drawn into the image, and the text strips are blank.
    """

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
        self.pixels = False  # true pixels, drawn by the library's widget `self.pixel_layer`
        self.pixel_layer: Widget | None = None
        self._layer_stale = False  # a new image or mark not yet given to the layer
        self._layer_at_s = 0.0  # time.monotonic() of the last update of the layer
        self._layer_timer: Timer | None = None

    def on_mount(self) -> None:
        self.set_pixels(pixel_view.support() is not None)  # the terminal's best, chosen at start

    def set_pixels(self, on: bool) -> bool:
        """True pixels on or off; False when asked for and the terminal cannot show them."""
        found = pixel_view.support()
        if on and found is None:
            return False
        if on and self.pixel_layer is None:
            self.pixel_layer = found.widget()
            self.pixel_layer.styles.display = "none"
            self.mount(self.pixel_layer)
        elif not on and self.pixel_layer is not None:
            self.pixel_layer.remove()
            self.pixel_layer = None
        self.pixels = on
        self._changed(at_once=True)
        return True

    def set_fine(self, fine: bool) -> None:
        self.fine = fine
        self._changed()

    def set_image(self, image: np.ndarray | None) -> None:
        self.image = image
        self._changed()

    def set_marker(self, marker_rc: tuple[int, int] | None) -> None:
        self.marker_rc = marker_rc
        if self.pixels:
            self._changed(at_once=True)
        self.refresh()

    def set_cursor(self, cursor_rc: tuple[int, int] | None) -> None:
        self.cursor_rc = cursor_rc
        if self.pixels:
            self._changed(at_once=True)
        self.refresh()

    def _changed(self, at_once: bool = False) -> None:
        self._strips = None
        self._layer_stale = True
        if self.pixels and self.is_on_screen:
            wait_s = self._layer_at_s + PIXEL_FRAME_PERIOD_S - time.monotonic()
            if at_once or wait_s <= 0:
                self._update_layer()
            elif self._layer_timer is None:  # the latest frame then, the ones between skipped
                self._layer_timer = self.set_timer(wait_s, self._layer_due)
        self.refresh()

    def _layer_due(self) -> None:
        self._layer_timer = None
        if self._layer_stale and self.pixels:
            self._update_layer()

    def on_show(self) -> None:
        if self._layer_stale:  # frames that came while the tab was hidden: only the last is drawn
            self._update_layer()

    def _update_layer(self) -> None:
        """The library's widget on the fitted cells, given the image (full size) with its marks."""
        layer, fit, found = self.pixel_layer, self.fit, pixel_view.support()
        self._layer_stale, self._layer_at_s = False, time.monotonic()
        if self._layer_timer is not None:
            self._layer_timer.stop()
            self._layer_timer = None
        if layer is None or found is None:
            return
        if self.image is None or fit is None:
            layer.styles.display = "none"
            return
        # A cross an image cell long and a screen pixel thick (at least one image pixel).
        arm_px = max(3, round(fit.cols_px / fit.width))
        thickness_px = max(1, round(fit.cols_px / (fit.width * found.cell_px[0])))
        image = pixel_view.marked_image(
            self.image, [(self.marker_rc, pixel_view.MARKER_BGR), (self.cursor_rc, pixel_view.CURSOR_BGR)],
            arm_px, thickness_px) if self.marker_rc or self.cursor_rc else self.image
        layer.styles.offset = (fit.x0, fit.y0)
        layer.styles.width, layer.styles.height = fit.width, fit.height
        layer.styles.display = "block"
        layer.image = pixel_view.to_pil(image)

    def cell_size_px(self) -> tuple[float, float] | None:
        """How many image pixels one cell shows (rows, cols): a cursor step of one cell."""
        fit = self.fit
        if fit is None:
            return None
        return (2 * fit.rows_px / fit.height_px, fit.cols_px / fit.width)

    def on_resize(self, event: events.Resize) -> None:
        self._changed(at_once=True)

    @property
    def fit(self) -> Fit | None:
        if self.image is None:
            return None
        found = pixel_view.support() if self.pixels else None
        return fit_image(self.image.shape[0], self.image.shape[1], self.size.width, self.size.height,
                         cell_px=found.cell_px if found else None)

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
        if self.pixels:  # the layer draws the image and its marks
            self._fit = None
            return [Strip([Segment(" " * width)], width)] * height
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
        """The pixel under the pointer; a click on the pixel layer comes here too (it bubbles)."""
        fit = self.fit
        region = self.content_region  # inside the border, in screen cells
        x, y = event.pointer_screen_x - region.x, event.pointer_screen_y - region.y
        if fit is None or not (0 <= x < region.width and 0 <= y < region.height):
            return
        cx, cy = int(x), int(y)
        fx, fy = x - cx, y - cy
        if fx == 0 and fy == 0:  # the terminal reports cells, not pixels: the cell's centre
            fx = fy = 0.5
        pixel = cell_to_pixel(fit, cx, cy, fx, fy)
        if pixel is not None:
            self.post_message(self.Clicked(self.view, *pixel, button=event.button))
