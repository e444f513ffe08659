"""The replay timeline: the playhead, the recording's length, its markers; click to seek.

Two lines across the screen (replay only): the markers, one symbol each, above
a bar from the window's start to its end (`ReplayService.window_ns()`: the whole
recording unless set), with the playhead on it, its time on the left and the
length on the right.

The widget owns the timeline's state: the replay it follows (handed down at
construction), its playhead tick (every `TICK_S`), and the markers and joint
angles read from the file once, on a thread of its own (`read_timeline`:
`TimelineLoaded`, which the widget keeps and which then bubbles up to the
screen for the plot). A click seeks, the wheel zooms, the screen's keys call
`zoom` and `jump`; after each the widget posts `Timeline.Moved` up (the
screen redraws what follows the playhead).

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
from pathlib import Path
from typing import TYPE_CHECKING

from rich.text import Text
from textual import events
from textual.message import Message
from textual.widget import Widget

from app.keymap import TIMELINE_SYMBOLS
from app.safe_text import shown
from recordings.errors import RecordingError
from recordings.markers import KINDS, Marker, next_marker, recording_markers
from recordings.reader import Recording
from recordings.series import JointSeries, joint_series
from rhino.numbers import duration_text

if TYPE_CHECKING:
    from app.lab.replay import ReplayService

TICK_S = 0.2  # the playhead (and the plot) follow at this period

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


@dataclass
class TimelineLoaded(Message):
    """The recording's markers and joint angles, read on a thread."""

    markers: Sequence[Marker]
    series: JointSeries | None
    problem: str = ""


def read_timeline(path: Path) -> TimelineLoaded:
    """Markers and joint angles of the recording at `path` (its own reader: one a thread)."""
    try:
        with Recording.open(path) as recording:
            return TimelineLoaded(recording_markers(recording), joint_series(recording))
    except RecordingError as exc:
        return TimelineLoaded((), None, f"timeline: {exc}")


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

    class Moved(Message):
        """The playhead or the window changed here (a seek, a zoom): what follows them redraws."""

    def __init__(self, replay: ReplayService, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self.replay = replay
        self.view: TimelineView | None = None
        self.markers: Sequence[Marker] = ()

    def on_mount(self) -> None:
        self.set_interval(TICK_S, self.tick)
        self.tick()
        path = self.replay.path
        self.run_worker(lambda: self.post_message(read_timeline(path)), thread=True, name="timeline")

    def on_timeline_loaded(self, message: TimelineLoaded) -> None:
        """Kept here; the message goes on up (the screen hands the plot the joint angles)."""
        self.show_markers(message.markers)

    def tick(self) -> None:
        """Follow the replay's clock and window."""
        replay, clock = self.replay, self.replay.clock
        self.show(TimelineView(clock.start_ns, clock.end_ns, replay.window_ns(), clock.position_ns))

    def show(self, view: TimelineView) -> None:
        if view != self.view:
            self.view = view
            self.refresh()

    # ------------------------------------------------------------ what the user does with it
    def seek(self, time_ns: int) -> None:
        self.replay.seek_to(time_ns)
        self.tick()
        self.post_message(self.Moved())

    def zoom(self, factor: float) -> None:
        """The window (what it shows, the plot plots and an export writes) `factor` times as long."""
        replay, clock = self.replay, self.replay.clock
        start, end = zoomed_window(replay.window_ns(), clock.position_ns, (clock.start_ns, clock.end_ns), factor)
        replay.set_window_ns(start, end)
        self.tick()
        self.post_message(self.Moved())

    def jump(self, direction: int) -> None:
        """To the next (+1) or previous (-1) marker; a notice says which (or that there is none)."""
        marker = next_marker(self.markers, self.replay.clock.position_ns, direction)
        if marker is None:
            where = "after" if direction > 0 else "before"
            self.notify(f"no marker {where} the playhead" if self.markers
                        else "this recording has no markers (program runs, Hanoi moves, e-stops, errors, ...)")
            return
        self.seek(marker.time_ns + 1)  # just after its message: the panes show what it did
        symbol = MARKER_SYMBOLS[marker.kind][0]
        self.notify(f"{symbol}  {shown(marker.label)}", title="marker", timeout=4)  # the recording's words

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
        self.zoom(0.5)

    def on_mouse_scroll_down(self, event: events.MouseScrollDown) -> None:
        event.stop()
        self.zoom(2.0)

    def on_click(self, event: events.Click) -> None:
        time_ns = self.time_at(event.x)
        if time_ns is not None:
            self.seek(time_ns)
