"""What every pane of the main screen is: attributes come down, messages go up.

The main screen calls `show_snapshot` on every `Pane` with each robot
snapshot it draws (on the UI thread); a pane asks for work by posting a
message, which bubbles up to the main screen, never by reaching into the app.
"""

from __future__ import annotations

from dataclasses import dataclass

from rich.text import Text
from textual.message import Message
from textual.widget import Widget
from textual.widgets import RichLog

from app.lab.activity_log import stamp_text
from app.safe_text import log_text, shown_text
from rhino.tasks.service import RobotSnapshot
from rhino.topics.messages import PaneState


@dataclass
class PaneStateChanged(Message):
    """What a pane shows of its own changed (live, the main screen records it on `/app/pane_state`)."""

    state: PaneState


class Pane(Widget):
    """The panes' base: `class X(Vertical, Pane)`. Pane goes after the layout class,
    because Textual takes a widget's default CSS along its first base only.

    A pane that shows something no other topic carries (fields typed, a mode, a
    refusal) says so with `state_changed()` and gives it as `shown_state()`; a
    replay hands it back to `restore_state` (an empty one: as the pane opened).
    """

    def show_snapshot(self, snapshot: RobotSnapshot) -> None:
        """A new robot snapshot; a pane that shows the robot draws its part of it."""

    def shown_states(self) -> tuple[PaneState, ...]:
        """What the pane shows of its own now (none: it records nothing of its own)."""
        return ()

    def restore_state(self, state: PaneState) -> None:
        """Show a recorded state (one of `shown_states()`'s keys; others are not this pane's)."""

    def state_changed(self) -> None:
        for state in self.shown_states():
            self.post_message(PaneStateChanged(state))


@dataclass
class PaneLog(Message):
    """A line for the session log (the Log pane and the recording)."""

    text: str


class LogPane(RichLog, Pane):
    """The session log: every action, refusal and error with its time."""

    def __init__(self, **kwargs) -> None:
        # No Rich markup: each line is read as Textual markup, as every other widget's (`log_text`).
        super().__init__(markup=False, wrap=True, max_lines=5000, **kwargs)

    def write_line(self, markup: str) -> None:
        """A live line: the app's markup, outside text in it escaped with `app.safe_text.shown`."""
        self.write(log_text(markup))

    def write_recorded(self, text: str, log_time_ns: int) -> None:
        """A replayed `/log` line, as the pane showed it live (time first): the recorded text
        is the line's characters (`app.lab.session_bus.SessionBus.log`), so it is shown as they are,
        never read as markup, its control characters visible, whatever the file holds."""
        self.write(Text.assemble((stamp_text(log_time_ns), "dim"), " ", shown_text(text)))
