"""The panes following the bus's messages: a replay's recorded ones, or a station's watched live.

A plain object the main screen makes at mount when its mode follows the bus
(`Mode.follows_bus`), handed the panes it drives (attributes down). It owns
what the screen used to keep for it: the bus's feed (`ReplayFeeds`, whose
thread only posts `ReplayFeed` messages to the screen), the recorded program,
its run and the Hanoi run the panes show, and the budget of the notices of
messages that do not decode. The screen's handlers call it on the UI thread:
`apply` for each message followed, `rebuild` after a seek (every pane from the
state at the new playhead, not accumulated).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from app.lab.replay_feeds import (
    ReplayFeeds,
    ReplayState,
    hanoi_state,
    program_from_listing,
    progress_from_run,
)
from app.screens.messages import ReplayFeed
from rhino.tasks.hanoi_runner import PROGRAM_NAME as HANOI_NAME
from rhino.tasks.program import Program
from rhino.text import LineBudget
from rhino.topics.bus import LOG, PANE_STATE, PROGRAM, RUN_LISTING, Bus, Envelope
from rhino.topics.messages import PaneState, RunListing

if TYPE_CHECKING:
    from textual.message import Message

    from app.lab.modes import Mode
    from app.panes.base import LogPane, Pane
    from app.panes.hanoi import HanoiPane
    from app.panes.pendant import PendantPane
    from rhino.tasks.run import RunProgress


class FollowedPanes:
    """See the module docstring."""

    def __init__(self, mode: Mode, bus: Bus, post: Callable[[Message], object], *, log: LogPane,
                 hanoi: HanoiPane, pendant: PendantPane, panes: Sequence[Pane]) -> None:
        self.mode = mode
        self.log, self.hanoi, self.pendant, self.panes = log, hanoi, pendant, panes
        self.program: Program = Program("untitled")  # the recorded program (its listing)
        self.player: RunProgress | None = None  # its recorded run, at the playhead
        self.hanoi_listing: RunListing | None = None
        # A file may hold thousands of messages that do not decode: one notice a second a topic.
        self.bad_budget = LineBudget(lines_per_s=1)
        self.feeds = ReplayFeeds(bus, lambda env: post(ReplayFeed(env)))

    def close(self) -> None:
        self.feeds.close()

    def show_program(self) -> None:
        self.pendant.show_program(self.program, self.player)

    def bad_message_text(self, topic: str, text: str) -> str | None:
        """The notice of a message that does not decode, or None (this topic was said this second)."""
        if not self.bad_budget.admit(topic):
            return None
        dropped = self.bad_budget.take_dropped(topic)
        return text + (f" ({dropped} more skipped)" if dropped else "")

    def apply(self, env: Envelope) -> None:
        """A message followed: the pane that shows it shows it."""
        mode = self.mode
        shows = mode.replay.index if mode.replay is not None else mode.remote
        if env.topic == LOG:
            if shows is not None and shows.shows_log_line(env):
                self.log.write_recorded(env.message.text, env.log_time_ns)
        elif env.topic == RUN_LISTING:
            listing: RunListing = env.message
            if listing.kind == "program":
                if listing.name != self.program.name:
                    self.player = None  # another program (loaded, or new): not played yet
                self.program = program_from_listing(listing)
                self.show_program()
            elif listing.kind == "hanoi":
                self.hanoi_listing = listing
                self.hanoi.show_recorded_run(listing, hanoi_state(listing, None))
        elif env.topic == PANE_STATE:
            self.restore(env.message)
        elif env.topic == PROGRAM:
            run = env.message
            if run.program == self.program.name:
                self.player = progress_from_run(run)
                self.show_program()
            elif self.hanoi_listing is not None and run.program == HANOI_NAME:
                self.hanoi.show_state(hanoi_state(self.hanoi_listing, run))

    def rebuild(self, state: ReplayState) -> None:
        """After a seek: every pane from the state at the new playhead."""
        self.log.clear()
        for env in state.log:
            self.log.write_recorded(env.message.text, env.log_time_ns)
        self.program = program_from_listing(state.program) if state.program else Program("untitled")
        self.player = progress_from_run(state.program_run) if state.program_run else None
        self.show_program()
        self.hanoi_listing = state.hanoi
        if state.hanoi is None:
            self.hanoi.reset_recorded_run()
        else:
            self.hanoi.show_recorded_run(state.hanoi, hanoi_state(state.hanoi, None))
            if state.hanoi_run is not None:
                self.hanoi.show_state(hanoi_state(state.hanoi, state.hanoi_run))
        for pane_state in state.panes:  # last: over what the rebuild above showed
            self.restore(pane_state)

    def restore(self, state: PaneState) -> None:
        """A recorded `/app/pane_state`: the pane it names shows it."""
        for pane in self.panes:
            pane.restore_state(state)
