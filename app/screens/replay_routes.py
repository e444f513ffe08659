"""The main screen's replay controls and what it does with the replayed messages (a mixin).

A station watched from the classroom (app/screens/remote_routes.py) feeds its live
messages through the same `ReplayFeed` path; it has no seek, so no rebuild.

In a replay the panes follow the recorded log lines, program listings and runs,
and their own recorded states (`/app/pane_state`: fields typed, modes, refusals)
(`ReplayFeed`, posted by the replay's thread), and after a seek every pane is
rebuilt from the state at the new playhead (`ReplayRebuild`, app/lab/replay_feeds.py).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from app.lab.replay_feeds import ReplayState, hanoi_state, program_from_listing, progress_from_run
from app.panes.base import LogPane
from app.panes.hanoi import HanoiPane
from app.safe_text import shown, shown_name
from app.screens.messages import ReplayBadMessage, ReplayFeed, ReplayRebuild
from rhino.tasks.hanoi_runner import PROGRAM_NAME as HANOI_NAME
from rhino.tasks.program import Program
from rhino.text import LineBudget
from rhino.topics.bus import LOG, PANE_STATE, PROGRAM, RUN_LISTING, Envelope
from rhino.topics.messages import PaneState, RunListing

if TYPE_CHECKING:
    from app.lab.session import LabSession
    from app.panes.base import Pane
    from rhino.tasks.run import RunProgress


class ReplayRoutes:
    """For `MainScreen`: the replay's controls (the session's `ReplayMode`), what the panes follow."""

    lab: LabSession
    panes: list[Pane]
    _replay_program: Program
    _replay_player: RunProgress | None
    _replay_hanoi: RunListing | None
    _bad_budget: LineBudget

    def action_replay(self, what: str) -> None:
        """Replay controls; in a live session they say how to replay."""
        replay, remote = self.lab.mode.replay, self.lab.mode.remote
        if remote is not None:
            self.notify(f"{shown_name(remote.name)} is watched live: there is nothing to pause or seek "
                        "(its recording replays with: rhino-lab replay FILE)")
            return
        if replay is None:
            self.notify("replay controls work when replaying: rhino-lab replay FILE")
            return
        if what == "toggle":
            replay.toggle_play()
        elif what == "slower":
            replay.change_rate(-1)
        elif what == "faster":
            replay.change_rate(+1)
        elif what == "back":
            replay.seek_by(-5.0)
        elif what == "forward":
            replay.seek_by(+5.0)
        elif what == "step":
            replay.step()
        self._show_robot_label()

    def watch_bad_messages(self, replay) -> None:
        """A recorded message that does not decode (a NaN in the world) is said, not drawn: the
        replay goes on. At most one notice a second a topic (a file may hold thousands)."""
        self._bad_budget = LineBudget(lines_per_s=1)
        replay.clock.on_bad_message = lambda topic, text: self.post_message(ReplayBadMessage(topic, text))

    def on_replay_bad_message(self, message: ReplayBadMessage) -> None:
        budget = self._bad_budget
        if not budget.admit(message.topic):
            return
        dropped = budget.take_dropped(message.topic)
        more = f" ({dropped} more skipped)" if dropped else ""
        self.notify(shown(message.text + more), title="replay", severity="warning", timeout=8)

    def on_replay_feed(self, message: ReplayFeed) -> None:
        """A replayed message the panes follow (the replay's thread posted it)."""
        if self.is_running:
            self._apply_replayed(message.envelope)

    def _apply_replayed(self, env: Envelope) -> None:
        mode = self.lab.mode
        shows = mode.replay.index if mode.replay is not None else mode.remote
        if env.topic == LOG:
            if shows is not None and shows.shows_log_line(env):
                self.query_one(LogPane).write_recorded(env.message.text, env.log_time_ns)
        elif env.topic == RUN_LISTING:
            listing: RunListing = env.message
            if listing.kind == "program":
                if listing.name != self._replay_program.name:
                    self._replay_player = None  # another program (loaded, or new): not played yet
                self._replay_program = program_from_listing(listing)
                self.show_program()
            elif listing.kind == "hanoi":
                self._replay_hanoi = listing
                self.query_one(HanoiPane).show_recorded_run(listing, hanoi_state(listing, None))
        elif env.topic == PANE_STATE:
            self._restore_pane_state(env.message)
        elif env.topic == PROGRAM:
            run = env.message
            if run.program == self._replay_program.name:
                self._replay_player = progress_from_run(run)
                self.show_program()
            elif self._replay_hanoi is not None and run.program == HANOI_NAME:
                self.query_one(HanoiPane).show_state(hanoi_state(self._replay_hanoi, run))

    def on_replay_rebuild(self, message: ReplayRebuild) -> None:
        """After a seek: every pane from the state at the new playhead, not accumulated."""
        if not self.is_running:
            return
        state: ReplayState = message.state  # type: ignore[assignment]
        log = self.query_one(LogPane)
        log.clear()
        for env in state.log:
            log.write_recorded(env.message.text, env.log_time_ns)
        self._replay_program = program_from_listing(state.program) if state.program else Program("untitled")
        self._replay_player = progress_from_run(state.program_run) if state.program_run else None
        self.show_program()
        pane = self.query_one(HanoiPane)
        self._replay_hanoi = state.hanoi
        if state.hanoi is None:
            pane.reset_recorded_run()
        else:
            pane.show_recorded_run(state.hanoi, hanoi_state(state.hanoi, None))
            if state.hanoi_run is not None:
                pane.show_state(hanoi_state(state.hanoi, state.hanoi_run))
        for pane_state in state.panes:  # last: over what the rebuild above showed
            self._restore_pane_state(pane_state)
        self._show_robot_label()

    def _restore_pane_state(self, state: PaneState) -> None:
        """A recorded `/app/pane_state`: the pane it names shows it."""
        for pane in self.panes:
            pane.restore_state(state)

    def action_export_window(self) -> None:
        """Export the timeline's window (app/replay_export.py); in a live session, say it works in replay."""
        from app.replay_export import ask_export_window

        ask_export_window(self)
