"""The main screen's replay controls and what it does with the replayed messages (a mixin).

A station watched from the classroom (app/screens/remote_routes.py) feeds its live
messages through the same `ReplayFeed` path; it has no seek, so no rebuild.

In a replay the panes follow the recorded log lines, program listings and runs,
and their own recorded states (`/app/pane_state`: fields typed, modes, refusals)
(`ReplayFeed`, posted by the replay's thread), and after a seek every pane is
rebuilt from the state at the new playhead (`ReplayRebuild`, app/lab/replay_feeds.py).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from app.safe_text import shown, shown_name
from app.screens.messages import ReplayBadMessage, ReplayFeed, ReplayRebuild

if TYPE_CHECKING:
    from app.lab.replay import ReplayService
    from app.lab.replay_feeds import ReplayState
    from app.lab.session import LabSession
    from app.screens.followed_panes import FollowedPanes


class ReplayRoutes:
    """For `MainScreen`: the replay's controls (the session's `ReplayMode`); the messages the panes
    follow go to `followed` (app/screens/followed_panes.py). Reads only what it declares, and
    textual's `Screen` (`notify`, `post_message`, `is_running`)."""

    lab: LabSession
    followed: FollowedPanes | None
    show_robot_label: Callable[[], None]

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
        self.show_robot_label()

    def watch_replay(self, replay: ReplayService) -> None:
        """On mount, before the clock starts: a seek rebuilds the panes; a recorded message that does
        not decode (a NaN in the world) is said, not drawn, and the replay goes on."""
        replay.add_rebuild_listener(lambda state: self.post_message(ReplayRebuild(state)))
        replay.clock.on_bad_message = lambda topic, text: self.post_message(ReplayBadMessage(topic, text))

    def on_replay_bad_message(self, message: ReplayBadMessage) -> None:
        text = self.followed.bad_message_text(message.topic, message.text) if self.followed else None
        if text is not None:
            self.notify(shown(text), title="replay", severity="warning", timeout=8)

    def on_replay_feed(self, message: ReplayFeed) -> None:
        """A replayed (or a station's) message the panes follow (the feed's thread posted it)."""
        if self.is_running and self.followed is not None:
            self.followed.apply(message.envelope)

    def on_replay_rebuild(self, message: ReplayRebuild) -> None:
        """After a seek: every pane from the state at the new playhead, not accumulated."""
        if not self.is_running or self.followed is None:
            return
        state: ReplayState = message.state
        self.followed.rebuild(state)
        self.show_robot_label()

    def action_export_window(self) -> None:
        """Export the timeline's window (app/replay_export.py); in a live session, say it works in replay."""
        from app.replay_export import ask_export_window

        ask_export_window(self, self.lab)
