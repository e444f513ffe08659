"""A line for the session's Log, from whoever holds the session (the main screen, a wizard).

Kept in the activity log (which the Log pane follows, and which goes onto `/log`)
unless the panes follow recorded or a station's lines (a replay, a station watched):
there the Log pane shows those only, and a notice still says what happened now.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from app.lab.session import LabSession


def note(lab: LabSession, text: str, level: str = "info") -> None:
    """`text` (the app's markup) into the session's Log, where this session keeps its own."""
    if not lab.mode.follows_bus:
        lab.activity.add(text, level)
