"""The replay timeline: the playhead, the recording's length, its markers; click to seek.

Two lines across the screen (replay only): the markers, one symbol each, above
a bar from the window's start to its end (`ReplayService.window_ns()`: the whole
recording unless set), with the playhead on it, its time on the left and the
length on the right. The screen hands it what to show (`show(...)`) and gets
`Timeline.Seek` back from a click.

>>> bar_column(5, 0, 10, 11), bar_column(-1, 0, 10, 11), bar_column(99, 0, 10, 11)
(5, 0, 10)
>>> clock_text(83.25)
'1:23.2'
>>> zoomed_window((0, 100), 30, (0, 100), 0.5), zoomed_window((20, 70), 30, (0, 100), 2.0)
((5, 55), (0, 100))
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from rich.text import Text
from textual import events
from textual.message import Message
from textual.widget import Widget

from app.keymap import TIMELINE_SYMBOLS
from recordings.markers import KINDS, Marker
from rhino.numbers import duration_text

# The colour of each kind's symbol (the symbols are app/keymap.py's TIMELINE_SYMBOLS).
_STYLES = {"program": "bold cyan", "hanoi": "bold magenta", "pick_place": "bold green",
           "estop": "bold white on red", "error": "bold red", "capture": "bold yellow"}
MARKER_SYMBOLS: dict[str, tuple[str, str]] = {kind: (TIMELINE_SYMBOLS[kind], _STYLES[kind]) for kind in KINDS}
# Where two markers fall on one column, the more urgent one shows.
_PRIORITY = ("estop", "error", "capture", "pick_place", "hanoi", "program")
_LEFT_COLS = 10  # "  12:34.5 " before the bar
_RIGHT_COLS = 1


def bar_column(time_ns: int, start_ns: int, end_ns: int, width: int) -> int:
    """The column (0..width-1) of `time_ns` on a bar of `width` columns from start to end (clamped)."""
    if end_ns <= start_ns or width <= 1:
        return 0
    fraction = (time_ns - start_ns) / (end_ns - start_ns)
    return max(0, min(width - 1, round(fraction * (width - 1))))


MIN_WINDOW_NS = 1_000_000_000  # zooming in stops at a second


def zoomed_window(window_ns: tuple[int, int], position_ns: int, whole_ns: tuple[int, int],
                  factor: float) -> tuple[int, int]:
    """The window `factor` times as long, around the playhead (kept inside the recording)."""
    (w0, w1), (a, b) = window_ns, whole_ns
    span = min(b - a, max(MIN_WINDOW_NS if b - a > MIN_WINDOW_NS else 1, round((w1 - w0) * factor)))
    centre = min(max(position_ns, w0), w1)
    start = min(max(a, centre - span // 2), b - span)
    return start, start + span


def clock_text(seconds: float) -> str:
    """`m:ss.s` (seconds into the recording; rhino.numbers.duration_text, truncated)."""
    return duration_text(seconds, 1)


@dataclass(frozen=True)
class TimelineView:
    """What the timeline shows: the recording's span, the window on it, the playhead (log times, ns)."""

    start_ns: int
    end_ns: int
    window_ns: tuple[int, int]
    position_ns: int


class Timeline(Widget):
    """The timeline of a replay (see the module's docstring)."""

    DEFAULT_CSS = """
    Timeline {
        height: 2;
        width: 1fr;
    }
    """

    @dataclass
    class Seek(Message):
        """A click on the bar: replay from `time_ns` (log time)."""

        time_ns: int

    @dataclass
    class Zoom(Message):
        """The mouse wheel over the timeline: the window `factor` times as long."""

        factor: float

    def __init__(self, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self.view: TimelineView | None = None
        self.markers: Sequence[Marker] = ()

    def show(self, view: TimelineView) -> None:
        if view != self.view:
            self.view = view
            self.refresh()

    def show_markers(self, markers: Sequence[Marker]) -> None:
        self.markers = tuple(markers)
        self.refresh()

    @property
    def bar_width(self) -> int:
        return max(2, self.size.width - _LEFT_COLS - _RIGHT_COLS - len(self._length_text()) - 1)

    def _length_text(self) -> str:
        v = self.view
        if v is None:
            return ""
        total = clock_text((v.end_ns - v.start_ns) / 1e9)
        w0, w1 = v.window_ns
        if (w0, w1) == (v.start_ns, v.end_ns):
            return total
        return f"{clock_text((w0 - v.start_ns) / 1e9)}-{clock_text((w1 - v.start_ns) / 1e9)} of {total}"

    def render(self) -> Text:
        v = self.view
        if v is None:
            return Text("timeline: reading the recording...", style="dim")
        width = self.bar_width
        w0, w1 = v.window_ns
        # Line 1: the markers in the window, above their column of the bar.
        cells: list[str | None] = [None] * width
        for m in self.markers:
            if w0 <= m.time_ns <= w1:
                col = bar_column(m.time_ns, w0, w1, width)
                old = cells[col]
                if old is None or _PRIORITY.index(m.kind) < _PRIORITY.index(old):
                    cells[col] = m.kind
        line = Text(" " * _LEFT_COLS)
        for kind in cells:
            if kind is None:
                line.append(" ")
            else:
                symbol, style = MARKER_SYMBOLS[kind]
                line.append(symbol, style)
        line.append("\n")
        # Line 2: playhead time, the bar with the playhead, the length.
        line.append(f"{clock_text((v.position_ns - v.start_ns) / 1e9):>{_LEFT_COLS - 1}} ", "bold")
        head = bar_column(v.position_ns, w0, w1, width)
        if v.position_ns < w0:
            glyph = "◀"
        elif v.position_ns > w1:
            glyph = "▶"
        else:
            glyph = "●"
        line.append("━" * head, "cyan")
        line.append(glyph, "bold yellow")
        line.append("─" * (width - head - 1), "dim")
        line.append(" " * _RIGHT_COLS + self._length_text(), "bold")
        return line

    def time_at(self, x: int) -> int | None:
        """The log time under column `x` of the widget, or None off the bar."""
        v = self.view
        col = x - _LEFT_COLS
        if v is None or not 0 <= col < self.bar_width:
            return None
        w0, w1 = v.window_ns
        return w0 + round(col / max(1, self.bar_width - 1) * (w1 - w0))

    def on_mouse_scroll_up(self, event: events.MouseScrollUp) -> None:
        event.stop()
        self.post_message(self.Zoom(0.5))

    def on_mouse_scroll_down(self, event: events.MouseScrollDown) -> None:
        event.stop()
        self.post_message(self.Zoom(2.0))

    def on_click(self, event: events.Click) -> None:
        time_ns = self.time_at(event.x)
        if time_ns is not None:
            self.post_message(self.Seek(time_ns))
