"""The main screen's timeline, replay footer and joint-angle plot (issue 15): their keys (a mixin).

The widgets own their state and timers: the timeline (`app/widgets/timeline.py`)
follows the replay's clock and reads the recording's markers and joint angles
on a thread; the plot (`app/widgets/joint_plot.py`) plots the last minute live,
the timeline's window in replay, and runs its timer only while shown. Here:
what is composed (a replay has the timeline and the replay footer), the keys
(`ctrl+g`, the zoom and marker keys: a live session says they are a replay's),
and what goes from one widget to the other through the screen (the joint
angles read; a seek or a zoom redraws the plot and the header).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from textual.app import ComposeResult
from textual.widgets import Footer

from app.safe_text import shown
from app.widgets.joint_plot import JointPlot
from app.widgets.replay_footer import ReplayFooter
from app.widgets.timeline import Timeline, TimelineLoaded

if TYPE_CHECKING:
    from app.lab.session import LabSession


class TimelineRoutes:
    """For `MainScreen`: reads only what it declares, and textual's `Screen` (`query`, `notify`)."""

    lab: LabSession
    log_line: Callable[..., None]
    show_robot_label: Callable[[], None]

    def compose_timeline(self) -> ComposeResult:
        """The plot panel (hidden), in replay the timeline, and the footer."""
        replay = self.lab.mode.replay
        plot = JointPlot(self.lab.bus, replay, id="joint-plot")
        plot.display = False
        yield plot
        if replay is not None:
            yield Timeline(replay, id="timeline")
            yield ReplayFooter()
        else:
            yield Footer()

    def _timeline(self, refusal: str) -> Timeline | None:
        """The replay's timeline; live, None and `refusal` said."""
        timeline = next(iter(self.query(Timeline)), None)
        if timeline is None:
            self.notify(refusal)
        return timeline

    def on_timeline_loaded(self, message: TimelineLoaded) -> None:
        """The timeline kept its markers; the plot gets the joint angles (read with them)."""
        self.query_one(JointPlot).use_replay_series(message.series)
        if message.problem:
            self.log_line(f"[red]{shown(message.problem)}[/]")  # it quotes the recording

    def on_timeline_moved(self, message: Timeline.Moved) -> None:
        self.show_robot_label()
        self.query_one(JointPlot).draw(force=True)

    def action_timeline_zoom(self, factor: float) -> None:
        timeline = self._timeline("the timeline is a replay's: rhino-lab replay FILE")
        if timeline is not None:
            timeline.zoom(factor)

    def action_timeline_marker(self, direction: int) -> None:
        """Jump to the next (+1) or previous (-1) marker of the timeline."""
        timeline = self._timeline("markers are on the replay's timeline: rhino-lab replay FILE")
        if timeline is not None:
            timeline.jump(direction)

    def action_toggle_plot(self) -> None:
        self.query_one(JointPlot).toggle()
