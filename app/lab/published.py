"""What a live session published last of what its screen shows: the program's listing, each pane's state.

Each goes onto the bus again only when it changed, so the recording (and a
replay of it) lists the steps and shows the panes' states as the session did,
without a copy at every redraw (a program may be 190,000 steps long). A plain
object (no textual); the main screen hands it what it shows.

>>> from rhino.config import load_default_config
>>> from rhino.tasks.program import Program
>>> from app.lab.session_bus import SessionBus
>>> published = PublishedStates(SessionBus(load_default_config(), "mark3"))
>>> program = Program("lab1")
>>> published.program(program), published.program(program)
(True, False)
"""

from __future__ import annotations

from app.lab.replay_feeds import program_listing
from app.lab.session_bus import SessionBus
from rhino.tasks.program import Program
from rhino.topics.bus import PANE_STATE
from rhino.topics.messages import PaneState, RunListing


class PublishedStates:
    """See the module docstring."""

    def __init__(self, session_bus: SessionBus) -> None:
        self.session_bus = session_bus
        self._program: Program | None = None  # the program the listing was made of
        self._listing: RunListing | None = None  # the listing last published
        self._panes: dict[str, PaneState] = {}  # the newest published of each pane

    def program(self, program: Program, listing: RunListing | None = None) -> bool:
        """The program's listing onto the bus if it changed (`listing`: made already, by a load's
        thread); whether it was published."""
        if program is self._program:
            return False  # a player's step, say: the steps are the same
        self._program = program
        listing = listing or program_listing(program)
        if listing == self._listing:
            return False
        self._listing = listing
        self.session_bus.run_listing(listing)
        return True

    def pane_state(self, state: PaneState) -> None:
        """A pane's state onto the bus if it changed."""
        if self._panes.get(state.pane) != state:
            self._panes[state.pane] = state
            self.session_bus.bus.publish(PANE_STATE, state)
