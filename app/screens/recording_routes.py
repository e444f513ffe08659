"""The main screen's recording handlers: start, stop, and a write that failed (a mixin).

`start_recording` opens the session's MCAP file (at mount with `--record`, or from
the palette), `stop_recording` finishes it, and `RecordingFailed` (posted from the
recorder's thread, a full disk say) is said at once; the header shows which.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from app.safe_text import shown, shown_name
from app.screens.messages import RecordingFailed, RecordingFinished
from app.widgets.header import SessionHeader

if TYPE_CHECKING:
    from app.lab.session import LabSession
    from app.lab.session_bus import SessionBus


class RecordingRoutes:
    """For `MainScreen`: the session's recording (`LabSession.start_recording`). Reads only what it
    declares, and textual's `Screen` (`query_one`, `notify`, `post_message`)."""

    lab: LabSession
    session: SessionBus
    log_line: Callable[..., None]

    def start_recording(self) -> None:
        remote = self.lab.mode.remote
        if remote is not None:
            self.notify(f"{shown_name(remote.name)} records its own session at the station: nothing is recorded here")
            return
        if self.session.recording_path is not None:
            problem = self.session.recording.problem if self.session.recording else ""
            self.notify(shown(f"the recording stopped ({problem}): Stop recording finishes it, then start anew")
                        if problem else f"already recording into {shown(self.session.recording_path)}")
            return
        notes = self.lab.start_recording(on_error=lambda text: self.post_message(RecordingFailed(text)))
        for note in notes:
            self.log_line(shown(note))  # a sentence with a path in it: no markup of ours
            self.notify(shown(note), severity="warning" if note.startswith(("not", "could")) else "information")
        path = self.session.recording_path
        self.query_one(SessionHeader).recording = str(path) if path else "not recording"
        if path:
            self.log_line(f"recording this session into {shown(path)}")

    def on_recording_failed(self, message: RecordingFailed) -> None:
        """A write failed (a full disk): said at once; the session goes on, the file is finished at stop.
        (A plain `on_` handler: `@on` is not seen on a mixin.)"""
        self.query_one(SessionHeader).recording = f"stopped, {message.text.split(' (', 1)[0]}"
        text = (f"recording stopped: {message.text}; what was written before is kept and finished when "
                "the recording is stopped (or at quit)")
        self.log_line(f"[red]{shown(text)}[/]", "error")
        self.notify(shown(text), title="recording", severity="error", timeout=15)

    def stop_recording(self) -> None:
        path, problem = self.session.finish_recording()
        if problem:
            self.log_line(f"[red]{shown(problem)}[/]", "error")
            self.notify(shown(problem), title="recording", severity="error", timeout=15)
        if path is not None:
            self.post_message(RecordingFinished(path))
            if not problem:
                self.log_line(f"recording finished: {shown(path)}")
                self.notify(f"recording saved: {shown(path)}")
            self.query_one(SessionHeader).recording = f"stopped ({path.name})"
        elif problem:
            self.query_one(SessionHeader).recording = "stopped, not finished"
