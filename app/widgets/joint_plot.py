"""The joint-angle plot: the five joint angles over time (live: the last minute; replay: the window).

A panel the user shows and hides (`ctrl+g`: `toggle`), drawn with textual-plot's
`PlotWidget` (Braille lines). It owns what it plots and its timer: live the last
minute off the bus (`history`, a `JointHistory`), in a replay the recording's
joint angles (`replay_series`, handed down once the timeline read them) in the
replay's window with the playhead. `draw` (every `TICK_S` while shown, and at
once, forced, after a seek or a new window) hands `show_series` a `JointSeries`
and the times to show; it redraws at most every `MIN_REDRAW_S` and only while
shown, so a hidden plot costs nothing and a shown one little.

`JointHistory` (plain, thread-safe) keeps the live joint states off the bus.

>>> from rhino.topics.bus import Bus, JOINT_STATES
>>> from rhino.topics.messages import JointStates
>>> bus = Bus(); h = JointHistory(bus, keep_s=60)
>>> _ = bus.publish(JOINT_STATES, JointStates.from_angles_deg([1, 2, 3, 4, 5]), 10**9)
>>> s = h.series(); s.names[0], s.times_ns.tolist(), s.angles_deg[0].tolist()
('joint1', [1000000000], [1.0, 2.0, 3.0, 4.0, 5.0])
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from typing import TYPE_CHECKING

import numpy as np
from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Vertical
from textual.widgets import Static
from textual_plot import HiResMode, PlotWidget

from recordings.series import JointSeries
from rhino.topics.bus import JOINT_STATES, Bus, Envelope
from rhino.topics.messages import joint_label

if TYPE_CHECKING:
    from textual.timer import Timer

    from app.lab.replay import ReplayService

LIVE_SPAN_S = 60.0  # the live plot shows the last minute
MIN_REDRAW_S = 0.5  # at most two redraws a second: the plot never holds up the panes
JOINT_STYLES = ("bright_red", "bright_green", "bright_yellow", "bright_cyan", "bright_white")
Y_MARGIN_DEG = 10.0
TICK_S = 0.2  # a shown plot follows the arm (or the playhead) at this period
PLOT_POINTS = 200  # the plot thins its data to about this many samples: a draw then takes tens of ms


TICK_STEPS_DEG = (5, 10, 15, 30, 45, 90, 180)  # steps a reader counts in, in degrees


def y_ticks_deg(lo_deg: float, hi_deg: float, rows: int) -> list[float]:
    """The y axis's ticks over [lo_deg, hi_deg]: multiples of the smallest step that leaves
    each label two rows apart on `rows` rows (a label a row would write one over the next).

    >>> y_ticks_deg(-135, 135, 7)
    [-90, 0, 90]
    >>> y_ticks_deg(-10, 40, 20)
    [-10, 0, 10, 20, 30, 40]
    """
    room = max(1, (rows + 1) // 2)
    for step in TICK_STEPS_DEG:
        first, last = math.ceil(lo_deg / step), math.floor(hi_deg / step)
        if last - first + 1 <= room:
            return [k * step for k in range(first, last + 1)]
    return []


class JointHistory:
    """The last `keep_s` seconds of `/robot/joint_states` (any thread publishes, the UI reads)."""

    def __init__(self, bus: Bus, keep_s: float = LIVE_SPAN_S) -> None:
        self.keep_ns = int(keep_s * 1e9)
        self.names: tuple[str, ...] = ()
        self.version = 0  # bumped by every sample: the plot redraws only on a change
        self._samples: deque[tuple[int, tuple[float, ...]]] = deque()
        self._lock = threading.Lock()
        # The latest too: an arm standing still since the start has a line from the first draw.
        self._subscription = bus.subscribe(JOINT_STATES, self._on_joints, with_latest=True)

    def _on_joints(self, envelope: Envelope) -> None:
        message = envelope.message
        with self._lock:
            if not self.names:
                self.names = tuple(j.name for j in message.joints)
            self._samples.append((envelope.log_time_ns, tuple(message.angles_deg)))
            while self._samples and self._samples[0][0] < envelope.log_time_ns - self.keep_ns:
                self._samples.popleft()
            self.version += 1

    def series(self) -> JointSeries:
        with self._lock:
            samples = list(self._samples)
            names = self.names
        times = np.array([t for t, _ in samples], dtype=np.int64)
        angles = np.array([a for _, a in samples], dtype=float).reshape(len(samples), len(names))
        return JointSeries(names, times, angles)

    def close(self) -> None:
        self._subscription.close()


def extended_to(series: JointSeries, time_ns: int) -> JointSeries:
    """`series` with its last angles held until `time_ns` (the arm stood still since)."""
    if not len(series) or series.times_ns[-1] >= time_ns:
        return series
    return JointSeries(series.names, np.append(series.times_ns, time_ns),
                       np.vstack([series.angles_deg, series.angles_deg[-1:]]))


class _BatchedPlot(PlotWidget):
    """`PlotWidget` with one canvas refresh a draw, not one a pixel (a draw took ~0.5 s without)."""

    def _render_plot(self) -> None:
        canvas = next(iter(self.query("#plot")), None)
        if canvas is None:
            super()._render_plot()
            return
        with canvas.batch_refresh():
            super()._render_plot()


class JointPlot(Vertical):
    """The plot panel: a title line and the plot."""

    DEFAULT_CSS = """
    JointPlot {
        height: 40%;
        min-height: 12;  /* the title, 7 rows of lines (3 labels), the frame and the x axis */
        border-top: solid $secondary;
    }
    JointPlot > #joint-plot-title {
        height: 1;
        color: $text-muted;
    }
    JointPlot > PlotWidget {
        height: 1fr;
    }
    """

    def __init__(self, bus: Bus, replay: ReplayService | None = None, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self.bus = bus
        self.replay = replay
        self.history: JointHistory | None = None  # live: made at mount
        self.replay_series: JointSeries | None = None  # a replay's, once read (`use_replay_series`)
        self._timer: Timer | None = None  # runs only while the plot is shown
        self._last_draw_s = 0.0
        self.min_redraw_s = MIN_REDRAW_S  # per plot: a test sets it long to see a draw held back
        self._drawn_key: object = None
        self.draws = 0  # how often it redrew (tests and benches read it)

    def compose(self) -> ComposeResult:
        yield Static("joint angles (deg)", id="joint-plot-title")
        plot = _BatchedPlot(allow_pan_and_zoom=False)
        plot.can_focus = False  # the panes keep the keys (arrows jog the arm)
        yield plot

    def on_mount(self) -> None:
        plot = self.query_one(PlotWidget)
        plot.margin_left = 7
        plot.margin_bottom = 2
        plot.margin_top = 0
        plot.set_xlabel("s")
        if self.replay is None:
            self.history = JointHistory(self.bus)

    def on_unmount(self) -> None:
        if self.history is not None:
            self.history.close()

    def use_replay_series(self, series: JointSeries | None) -> None:
        """The recording's joint angles (read with the timeline's markers), plotted from now."""
        self.replay_series = series.without_repeats() if series is not None else None
        self.draw(force=True)

    def toggle(self) -> None:
        """Shown or hidden; its timer runs only while it is shown."""
        self.display = not self.display
        if self.display:
            if self._timer is None:
                self._timer = self.set_interval(TICK_S, self.draw)
            else:
                self._timer.resume()
            self.call_after_refresh(self.draw, True)  # once it has its size
        elif self._timer is not None:
            self._timer.pause()

    def draw(self, force: bool = False) -> None:
        """Live: the last minute, up to now; replay: the window, with the playhead."""
        if not self.is_mounted or not self.display:
            return
        replay = self.replay
        if replay is None:
            history = self.history
            if history is None:
                return
            now_ns = self.bus.clock_ns()
            series = extended_to(history.series().without_repeats(), now_ns)
            series = series.window(int(series.times_ns[0]) if len(series) else 0, now_ns, max_points=PLOT_POINTS)
            self.show_series(series, now_ns, (-LIVE_SPAN_S, 0.0), title="joint angles (deg), last 60 s",
                             key=(history.version, now_ns // 1_000_000_000), force=force)
            return
        if self.replay_series is None:
            return
        clock = replay.clock
        w0, w1 = replay.window_ns()
        series = self.replay_series.window(w0, w1, max_points=PLOT_POINTS)
        step_ns = max(1, (w1 - w0) // PLOT_POINTS)
        self.show_series(series, clock.start_ns, ((w0 - clock.start_ns) / 1e9, (w1 - clock.start_ns) / 1e9),
                         playhead_ns=clock.position_ns, title="joint angles (deg), the window",
                         key=(w0, w1, clock.position_ns // step_ns), force=force)

    def show_series(self, series: JointSeries, zero_ns: int, x_range_s: tuple[float, float],
                    playhead_ns: int | None = None, title: str = "", key: object = None,
                    force: bool = False) -> bool:
        """Draw `series` with times in seconds after `zero_ns`, the x axis over `x_range_s`.

        `key` says what is drawn: the same key as last time draws nothing; a new one
        waits for `min_redraw_s` after the last draw unless `force`. Returns whether it drew.
        """
        now = time.monotonic()
        if not self.display or (key is not None and key == self._drawn_key):
            return False
        if not force and now - self._last_draw_s < self.min_redraw_s:
            return False
        self._last_draw_s, self._drawn_key = now, key
        self.draws += 1
        # The legend is the title line (a boxed legend would hide the start of the lines).
        legend = Text(title or "joint angles (deg)", style="dim")
        for j, name in enumerate(series.names):
            legend.append("  ")
            legend.append(f"━ {joint_label(name)}", JOINT_STYLES[j % len(JOINT_STYLES)])
        if playhead_ns is not None:
            legend.append("  │ playhead", "bold white")
        self.query_one("#joint-plot-title", Static).update(legend)
        plot = self.query_one(PlotWidget)
        plot.clear()
        x_s = (series.times_ns - zero_ns) / 1e9
        for j in range(len(series.names) if len(x_s) else 0):
            plot.plot(x_s, series.angles_deg[:, j], line_style=JOINT_STYLES[j % len(JOINT_STYLES)],
                      hires_mode=HiResMode.BRAILLE)
        if playhead_ns is not None:
            plot.add_v_line((playhead_ns - zero_ns) / 1e9, "bold white")
        plot.set_xlimits(*x_range_s)
        if series.angles_deg.size:
            # Fixed limits a little beyond the data: the autoscale puts the extremes on the frame.
            lo, hi = float(series.angles_deg.min()) - Y_MARGIN_DEG, float(series.angles_deg.max()) + Y_MARGIN_DEG
            plot.set_ylimits(lo, hi)
            # Our ticks, two rows apart (the library's own crowd a short plot: "--50").
            rows = max(1, plot.query_one("#plot").size.height - 2)  # inside the frame
            plot.set_yticks(y_ticks_deg(lo, hi, rows))
        return True
