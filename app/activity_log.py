"""The session's log: every action, refusal and error, kept, stamped and published.

A plain object (no textual): the main screen writes each stamped line to the
Log pane; the same text goes onto the bus (`/log`) for the recording.

>>> from rhino.config import load_default_config
>>> log = ActivityLog(SessionBus(load_default_config(), "mark3"))
>>> log.stamp = lambda: "12:00:00"
>>> log.add("[red]jog F failed[/]")
'[dim]12:00:00[/] [red]jog F failed[/]'
>>> log.lines
['[red]jog F failed[/]']
"""

from __future__ import annotations

import time
from collections.abc import Callable

from app.session import SessionBus


class ActivityLog:
    def __init__(self, session: SessionBus) -> None:
        self.session = session
        self.lines: list[str] = []  # as written, with their markup
        self.stamp: Callable[[], str] = lambda: time.strftime("%H:%M:%S")

    def add(self, text: str, level: str = "info") -> str:
        """Keep and publish `text`; returns the line for the Log pane (time first)."""
        self.lines.append(text)
        self.session.log(text, level)
        return f"[dim]{self.stamp()}[/] {text}"
