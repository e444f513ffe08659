"""The main screen's timeline, replay footer and joint-angle plot (issue 15).

A mixin of `MainScreen` (plain `on_...` handlers, which Textual finds along the
MRO), like `VisionRoutes`:

- in replay, the timeline above the footer (`app/widgets/timeline.py`), fed every
  `TICK_S` from the replay clock and `ReplayService.window_ns()`; its markers are
  read from the file once, on a thread (`recordings/markers.py`), with the joint
  angles for the plot (`recordings/series.py`); and the replay footer;
- live and in replay, the joint-angle plot (`ctrl+g` shows / hides it): live the
  last minute off the bus (`JointHistory`), in replay the timeline's window with
  the playhead. Its timer runs only while it is shown.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from textual.app import ComposeResult
from textual.message import Message
from textual.timer import Timer
from textual.widgets import Footer

from app.safe_text import shown
from app.widgets.joint_plot import LIVE_SPAN_S, JointHistory, JointPlot
from app.widgets.replay_footer import ReplayFooter
from app.widgets.timeline import MARKER_SYMBOLS, Timeline, TimelineView, zoomed_window
from recordings.errors import RecordingError
from recordings.markers import Marker, next_marker, recording_markers
from recordings.reader import Recording
from recordings.series import JointSeries, joint_series

if TYPE_CHECKING:
    from app.lab.session import LabSession
    from app.lab.session_bus import SessionBus

TICK_S = 0.2  # the timeline's playhead and the plot follow at this period
PLOT_POINTS = 200  # the plot thins its data to about this many samples: a draw then takes tens of ms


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


def extended_to(series: JointSeries, time_ns: int) -> JointSeries:
    """`series` with its last angles held until `time_ns` (the arm stood still since)."""
    import numpy as np

    if not len(series) or series.times_ns[-1] >= time_ns:
        return series
    return JointSeries(series.names, np.append(series.times_ns, time_ns),
                       np.vstack([series.angles_deg, series.angles_deg[-1:]]))


class TimelineRoutes:
    """Mixed into MainScreen: it has `lab`, `session`, `query_one`, `set_interval`, ..."""

    lab: LabSession
    session: SessionBus
    _timeline_markers: Sequence[Marker] = ()
    _replay_series: JointSeries | None = None
    _joint_history: JointHistory | None = None
    _timeline_timer: Timer | None = None
    _plot_timer: Timer | None = None

    def compose_timeline(self) -> ComposeResult:
        """The plot panel (hidden), in replay the timeline, and the footer."""
        plot = JointPlot(id="joint-plot")
        plot.display = False
        yield plot
        if self.lab.mode.replay is not None:
            yield Timeline(id="timeline")
            yield ReplayFooter()
        else:
            yield Footer()

    def start_timeline(self) -> None:
        """On mount: the timeline's feed and its markers (replay), the plot's data (live)."""
        replay = self.lab.mode.replay
        if replay is None:
            self._joint_history = JointHistory(self.session.bus)
            return
        self._timeline_timer = self.set_interval(TICK_S, self._tick_timeline)
        self._tick_timeline()
        path = replay.path
        self.run_worker(lambda: self.post_message(read_timeline(path)), thread=True, name="timeline")

    def stop_timeline(self) -> None:
        if self._joint_history is not None:
            self._joint_history.close()

    def on_timeline_loaded(self, message: TimelineLoaded) -> None:
        self._timeline_markers = tuple(message.markers)
        self._replay_series = message.series.without_repeats() if message.series is not None else None
        self.query_one(Timeline).show_markers(message.markers)
        if message.problem:
            self.log_line(f"[red]{shown(message.problem)}[/]")  # it quotes the recording
        self._draw_plot(force=True)

    # ------------------------------------------------------------ the playhead
    def _timeline_view(self) -> TimelineView | None:
        replay = self.lab.mode.replay
        if replay is None:
            return None
        clock = replay.clock
        return TimelineView(clock.start_ns, clock.end_ns, replay.window_ns(), clock.position_ns)

    def _tick_timeline(self) -> None:
        view = self._timeline_view()
        if view is not None and self.is_running:
            self.query_one(Timeline).show(view)

    def on_timeline_seek(self, message: Timeline.Seek) -> None:
        self._seek_replay(message.time_ns)

    def _seek_replay(self, time_ns: int) -> None:
        replay = self.lab.mode.replay
        if replay is None:
            return
        replay.seek_to(time_ns)
        self._tick_timeline()
        self._show_robot_label()
        self._draw_plot(force=True)

    def on_timeline_zoom(self, message: Timeline.Zoom) -> None:
        self.action_timeline_zoom(message.factor)

    def action_timeline_zoom(self, factor: float) -> None:
        """The timeline's window (what it shows, the plot plots and an export writes) `factor` times as long."""
        replay = self.lab.mode.replay
        if replay is None:
            self.notify("the timeline is a replay's: rhino-lab replay FILE")
            return
        clock = replay.clock
        whole = (clock.start_ns, clock.end_ns)
        start, end = zoomed_window(replay.window_ns(), clock.position_ns, whole, factor)
        replay.set_window_ns(start, end)
        self._tick_timeline()
        self._draw_plot(force=True)

    def action_timeline_marker(self, direction: int) -> None:
        """Jump to the next (+1) or previous (-1) marker of the timeline."""
        replay = self.lab.mode.replay
        if replay is None:
            self.notify("markers are on the replay's timeline: rhino-lab replay FILE")
            return
        marker = next_marker(self._timeline_markers, replay.clock.position_ns, direction)
        if marker is None:
            where = "after" if direction > 0 else "before"
            self.notify(f"no marker {where} the playhead" if self._timeline_markers
                        else "this recording has no markers (program runs, Hanoi moves, e-stops, errors, ...)")
            return
        self._seek_replay(marker.time_ns + 1)  # just after its message: the panes show what it did
        symbol = MARKER_SYMBOLS[marker.kind][0]
        self.notify(f"{symbol}  {shown(marker.label)}", title="marker", timeout=4)  # the recording's words

    # ------------------------------------------------------------ the plot
    def action_toggle_plot(self) -> None:
        plot = self.query_one(JointPlot)
        plot.display = not plot.display
        if plot.display:
            if self._plot_timer is None:
                self._plot_timer = self.set_interval(TICK_S, self._draw_plot)
            else:
                self._plot_timer.resume()
            self.call_after_refresh(self._draw_plot, True)  # once it has its size
        elif self._plot_timer is not None:
            self._plot_timer.pause()

    def _draw_plot(self, force: bool = False) -> None:
        if not self.is_running:
            return
        plot = self.query_one(JointPlot)
        if not plot.display:
            return
        replay = self.lab.mode.replay
        if replay is None:
            history = self._joint_history
            if history is None:
                return
            now_ns = self.session.bus.clock_ns()
            series = extended_to(history.series().without_repeats(), now_ns)
            series = series.window(int(series.times_ns[0]) if len(series) else 0, now_ns, max_points=PLOT_POINTS)
            plot.show_series(series, now_ns, (-LIVE_SPAN_S, 0.0), title="joint angles (deg), last 60 s",
                             key=(history.version, now_ns // 1_000_000_000), force=force)
            return
        if self._replay_series is None:
            return
        clock = replay.clock
        w0, w1 = replay.window_ns()
        series = self._replay_series.window(w0, w1, max_points=PLOT_POINTS)
        step_ns = max(1, (w1 - w0) // PLOT_POINTS)
        plot.show_series(series, clock.start_ns, ((w0 - clock.start_ns) / 1e9, (w1 - clock.start_ns) / 1e9),
                         playhead_ns=clock.position_ns, title="joint angles (deg), the window",
                         key=(w0, w1, clock.position_ns // step_ns), force=force)
