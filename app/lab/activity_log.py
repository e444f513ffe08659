"""The session's log: every action, refusal and error, kept, stamped and published.

A plain object (no textual): its listeners (`listen`; the main screen's Log
pane) get each stamped line; the same text goes onto the bus (`/log`, named `LOG_PANE_NAME`) for
the recording, stamped with the time the bus gave it, so a replay shows the
line as the Log pane showed it.

>>> from rhino.config import load_default_config
>>> log = ActivityLog(SessionBus(load_default_config(), "mark3"))
>>> log.stamp = lambda: "12:00:00"
>>> log.add("[red]jog F failed[/]")
'[dim]12:00:00[/] [red]jog F failed[/]'
>>> log.lines
['[red]jog F failed[/]']
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable

from app.lab.session_bus import SessionBus

# The `/log` name of the Log pane's lines (other publishers' lines, e.g. the robot
# service's failures, which the pane words its own way, keep "rhino-lab").
LOG_PANE_NAME = "rhino-lab.log-pane"


_TAG = re.compile(r"(?<!\\)\[/?[a-z ]*\]")


def strip_tags(markup: str) -> str:
    """The words of a line of the app's own markup, without textual (the app gives the log
    `app.safe_text.markup_plain`, which reads escaped outside text too).

    >>> strip_tags("[red]jog F failed[/] at [b]F[/b]")
    'jog F failed at F'
    """
    return _TAG.sub("", markup)


def stamp_text(log_time_ns: int) -> str:
    """The time a log line shows: local wall time, to the second.

    >>> len(stamp_text(0)), stamp_text(0).count(":")
    (8, 2)
    """
    return time.strftime("%H:%M:%S", time.localtime(log_time_ns / 1e9))


class ActivityLog:
    def __init__(self, session: SessionBus, plain: Callable[[str], str] = strip_tags) -> None:
        self.session = session
        # A line's words, recorded on `/log`: what the Log pane shows of its markup.
        self.plain = plain
        self.lines: list[str] = []  # as written, with their markup
        # None: the time the bus stamped the line with (tests set a fixed one).
        self.stamp: Callable[[], str] | None = None
        self._listeners: list[Callable[[str, str], None]] = []

    def listen(self, listener: Callable[[str, str], None]) -> None:
        """`listener(line, level)` for each line added, on the thread that added it (the
        Log pane follows the log so: a wizard, which has the session only, logs too)."""
        self._listeners.append(listener)

    def add(self, text: str, level: str = "info") -> str:
        """Keep and publish `text`; returns the line for the Log pane (time first)."""
        self.lines.append(text)
        envelope = self.session.log(self.plain(text), level, name=LOG_PANE_NAME)
        stamp = self.stamp() if self.stamp is not None else stamp_text(envelope.log_time_ns)
        line = f"[dim]{stamp}[/] {text}"
        for listener in list(self._listeners):
            listener(line, level)
        return line
