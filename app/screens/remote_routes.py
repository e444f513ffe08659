"""The main screen watching a station from the classroom: live, read-only (a mixin; issue 17).

The station's messages come onto the session bus from the network
(`RemoteService`, app/lab/remote.py) and the panes follow them as they follow a
replay's (`ReplayFeeds` -> `ReplayFeed`, app/screens/replay_routes.py): the
Log pane's lines, the program and Hanoi progress, the panes' own states, and
the camera's thumbnails in the Vision pane (`ReplayFrameSource`, the replay's
camera path, without a recording to index). No timeline, no seeking, nothing
recorded here. The e-stop key asks the station to stop (the session's `WatchedMode`, on a
thread: the answer takes up to about 2 s) and each station's answer is
notified here; the e-stop clears only at the station. The camera's
thumbnails are the session's camera (app/lab/session_camera.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from textual.message import Message
from textual.widgets import Static

from app.safe_text import shown, shown_name
from app.widgets.header import SessionHeader

if TYPE_CHECKING:
    from app.lab.session import LabSession

NOT_RECORDED = "not here (the station records its own session)"
SEVERITIES = ("information", "warning", "error")


@dataclass
class RemoteEstopAnswered(Message):
    """The station's answers to the e-stop (severity, text each), from the asking thread."""

    notices: tuple[tuple[str, str], ...]


class RemoteRoutes:
    """For `MainScreen`: the panes follow a station watched (the session's `WatchedMode`); its
    e-stop is the session's (`LabSession.estop`), whose answers come back here. Reads only `lab`,
    and textual's `Screen` (`query_one`, `notify`); the panes follow the station through the
    screen's `followed` (app/screens/followed_panes.py), made at mount."""

    lab: LabSession

    def start_remote_view(self) -> None:
        """On mount: the header and the e-stop banner name the station."""
        remote = self.lab.mode.remote
        assert remote is not None
        self.query_one(SessionHeader).recording = NOT_RECORDED
        self.query_one("#estop-banner", Static).update(
            f"E-STOP at {shown_name(remote.name)}: every motor halted. It clears only at the station.")

    def on_remote_estop_answered(self, message: RemoteEstopAnswered) -> None:
        for severity, text in message.notices:
            # The station's name and its answer come from the network.
            self.notify(shown(text), title="E-STOP", severity=severity if severity in SEVERITIES else "error",
                        timeout=8)
