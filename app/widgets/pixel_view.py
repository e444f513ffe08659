"""True pixels: the Vision pane's views drawn by textual-image where the terminal can show images.

A terminal with the Kitty graphics protocol (drawn with Unicode placeholders,
so Textual lays it out like text) or Sixel shows the frame in its own pixels:
a 640x480 frame in a view of 64 x 24 cells of 10 x 20 px is drawn 1:1, and a
click maps to the exact pixel (`image_view.cell_to_pixel` with the pointer's
place inside the cell). Elsewhere (tmux, screen, plain SSH to a text
terminal) the half-block and Braille views stay.

Choosing is in two steps. `env_choice` reads the environment only:
`RHINO_LAB_PIXELS` (auto, kitty, sixel or off) when the user sets it, never
pixels inside tmux or screen otherwise (tried in tmux 3 with kitty forced:
tmux swallows the image messages and the screen is garbled; the library does
not wrap them in tmux's passthrough), Kitty or Ghostty by their variables, and "ask" for any other
terminal. `detect()` then imports the library, whose import asks the terminal
(Sixel first, then Kitty) and reads its cell size. That must happen before
Textual reads stdin, so `app/cli/app_cmd.py` calls `detect()` just before
`app.run()`; the tests and the headless commands never do, and get text views.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

PIXELS_ENV = "RHINO_LAB_PIXELS"
CHOICES = ("auto", "kitty", "sixel", "off")
# Marks drawn into the image (BGR): the last click magenta, the keyboard cursor yellow, as
# the text views' glyphs (image_view.MARKER_STYLE, CURSOR_STYLE).
MARKER_BGR = (255, 0, 255)
CURSOR_BGR = (0, 255, 255)


@dataclass(frozen=True)
class PixelSupport:
    """What the terminal can draw: the protocol, the library's widget for it, a cell's size."""

    protocol: str  # "kitty" or "sixel"
    widget: type  # a textual_image.widget class
    cell_px: tuple[int, int]  # one terminal cell's (width, height) in pixels

    @property
    def name(self) -> str:
        return {"kitty": "Kitty graphics", "sixel": "Sixel"}.get(self.protocol, self.protocol)


_support: PixelSupport | None = None
_reason = "the terminal was not asked (true pixels are chosen when the app starts)"


def support() -> PixelSupport | None:
    """The terminal's true pixels, as `detect()` found them (None: text views only)."""
    return _support


def reason() -> str:
    """Why there are no true pixels (when `support()` is None)."""
    return _reason


def in_multiplexer(env: Mapping[str, str]) -> bool:
    """Inside tmux or GNU screen.

    >>> in_multiplexer({"TMUX": "/tmp/tmux-0/default,42,0"}), in_multiplexer({"TERM": "screen-256color"})
    (True, True)
    >>> in_multiplexer({"TERM": "xterm-kitty"})
    False
    """
    term = env.get("TERM", "")
    return bool(env.get("TMUX") or env.get("STY")) or term.startswith(("tmux", "screen"))


def env_choice(env: Mapping[str, str], is_tty: bool) -> tuple[str, str]:
    """(choice, why) from the environment alone: "kitty", "sixel", "off", or "ask" the terminal.

    >>> env_choice({"TERM": "xterm-kitty", "KITTY_WINDOW_ID": "1"}, True)[0]
    'kitty'
    >>> env_choice({"TMUX": "/tmp/tmux-0/default,1,0", "KITTY_WINDOW_ID": "1"}, True)
    ('off', 'inside tmux or screen, which do not pass Kitty or Sixel images on')
    >>> env_choice({"TMUX": "x", "RHINO_LAB_PIXELS": "Sixel"}, True)
    ('sixel', 'RHINO_LAB_PIXELS=sixel')
    >>> env_choice({"TERM": "xterm-256color"}, True)[0], env_choice({"TERM": "xterm-256color"}, False)[0]
    ('ask', 'off')
    >>> env_choice({"RHINO_LAB_PIXELS": "yes"}, True)[1]
    'RHINO_LAB_PIXELS=yes: expected one of auto, kitty, sixel, off (text views used)'
    """
    asked = env.get(PIXELS_ENV, "").strip().lower()
    if asked and asked not in CHOICES:
        return "off", f"{PIXELS_ENV}={env[PIXELS_ENV].strip()}: expected one of {', '.join(CHOICES)} (text views used)"
    if asked in ("kitty", "sixel"):
        return asked, f"{PIXELS_ENV}={asked}"
    if asked == "off":
        return "off", f"{PIXELS_ENV}=off"
    if in_multiplexer(env):
        return "off", "inside tmux or screen, which do not pass Kitty or Sixel images on"
    if not is_tty:
        return "off", "the output is not a terminal"
    term = env.get("TERM", "")
    if env.get("KITTY_WINDOW_ID") or term == "xterm-kitty":
        return "kitty", "Kitty"
    if env.get("TERM_PROGRAM", "").lower() == "ghostty" or term == "xterm-ghostty":
        return "kitty", "Ghostty"
    return "ask", "the terminal's answer"


def detect(env: Mapping[str, str] | None = None) -> PixelSupport | None:
    """Choose true pixels for this run (once, before Textual starts); see the module docstring."""
    global _support, _reason
    stdout = sys.__stdout__
    choice, why = env_choice(os.environ if env is None else env, bool(stdout and stdout.isatty()))
    _support = None
    if choice == "off":
        _reason = why
        return None
    try:
        # On a terminal, this import asks it for Sixel, then Kitty graphics (0.1 s each at most).
        import textual_image.renderable as found
        import textual_image.widget as widgets
        from textual_image._terminal import get_cell_size
        cell = get_cell_size()
    except Exception as exc:  # noqa: BLE001 - no image library or no terminal: text views, said why
        _reason = f"textual-image could not start: {exc}"
        return None
    if choice == "ask":
        choice = {found.SixelImage: "sixel", found.TGPImage: "kitty"}.get(found.Image, "")
        if not choice:
            _reason = "the terminal answered neither the Kitty graphics nor the Sixel query"
            return None
    widget = widgets.TGPImage if choice == "kitty" else widgets.SixelImage
    _support = PixelSupport(choice, widget, (int(cell.width), int(cell.height)))
    _reason = ""
    return _support


def marked_image(image: np.ndarray, marks: Sequence[tuple[tuple[int, int] | None, tuple[int, int, int]]],
                 arm_px: int, thickness_px: int) -> np.ndarray:
    """A copy of `image` (BGR or grey) with a cross at each marked pixel (row, col), in its colour.

    The cross leaves its centre pixel clear, so the marked pixel itself shows;
    a black edge keeps it visible on any colour. Marks that are None are skipped.

    >>> img = np.zeros((9, 9), np.uint8)
    >>> out = marked_image(img, [((4, 4), MARKER_BGR)], arm_px=3, thickness_px=1)
    >>> out.shape, tuple(int(v) for v in out[4, 7]), tuple(int(v) for v in out[4, 4])
    ((9, 9, 3), (255, 0, 255), (0, 0, 0))
    """
    out = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR) if image.ndim == 2 else image[:, :, :3].copy()
    gap = thickness_px
    for rc, colour in marks:
        if rc is None:
            continue
        row, col = int(rc[0]), int(rc[1])
        for edge, width in (((0, 0, 0), thickness_px + 2), (colour, thickness_px)):
            for dr, dc in ((0, 1), (0, -1), (1, 0), (-1, 0)):
                start = (col + dc * gap, row + dr * gap)
                end = (col + dc * arm_px, row + dr * arm_px)
                cv2.line(out, start, end, edge, width)
        if 0 <= row < out.shape[0] and 0 <= col < out.shape[1]:
            out[row, col] = image[row, col, :3] if image.ndim == 3 else image[row, col]
    return out


def to_pil(image: np.ndarray):
    """The library takes PIL images: BGR or grey uint8 to RGB or L, the full size.

    >>> to_pil(np.zeros((480, 640, 3), np.uint8)).size
    (640, 480)
    """
    from PIL import Image  # pillow comes with textual-image

    if image.ndim == 2:
        return Image.fromarray(np.ascontiguousarray(image))
    return Image.fromarray(np.ascontiguousarray(image[:, :, 2::-1]))
