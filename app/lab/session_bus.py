"""The app's session: its topic bus and the recording of everything on it.

`SessionBus` is what the app's parts publish through: robot snapshots (on the
robot service's thread), every command on the serial line, pendant events,
program and Hanoi runs and log lines. The recorder subscribes to the whole bus.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from recordings.errors import RecordingError
from recordings.session import (
    SessionInfo,
    SessionRecording,
    default_record_dir,
    start_session_recording,
)
from rhino.config import RobotConfig
from rhino.tasks.hanoi_runner import HanoiRunState
from rhino.tasks.run import RunProgress
from rhino.tasks.service import ActionEvent, RobotService, RobotSnapshot
from rhino.topics.bus import COMMAND, LOG, PENDANT, PROGRAM, RUN_LISTING, Bus, Envelope
from rhino.topics.messages import ControllerCommand, LogLine, PendantEvent, RunListing
from rhino.topics.robot_state import publish_robot_state


class SessionBus:
    def __init__(self, config: RobotConfig, protocol: str, bus: Bus | None = None) -> None:
        self.bus = bus or Bus()
        self.config = config
        self.protocol = protocol
        self.command_source = "pendant"
        self.recording: SessionRecording | None = None

    # ------------------------------------------------------------ publishers
    def robot_event(self, event: object) -> None:
        """A robot service listener (its thread): snapshots that changed, failures."""
        if isinstance(event, RobotSnapshot):
            publish_robot_state(self.bus, self.config, event)
        elif isinstance(event, ActionEvent) and event.phase == "failed":
            self.log(f"{event.name} failed ({event.error_type}): {event.error}", "error")  # words, no markup

    def command(self, command: bytes, reply: bytes) -> None:
        """Every exchange on the serial line (the controller's thread)."""
        self.bus.publish(COMMAND, ControllerCommand.from_exchange(command, reply, self.command_source, self.protocol))

    def pendant(self, key: str, command: str) -> None:
        self.bus.publish(PENDANT, PendantEvent(key=key, action="press", command=command))

    def program(self, state: RunProgress | HanoiRunState) -> None:
        """A program, Hanoi or pick-and-place run's progress, as `/rhino/program` (any thread)."""
        self.bus.publish(PROGRAM, state.program_run())

    def log(self, text: str, level: str = "info", name: str = "rhino-lab") -> Envelope:
        """`text`, words without markup (the Log pane's lines come through `ActivityLog`, which
        records the words its markup shows), onto `/log`."""
        return self.bus.publish(LOG, LogLine(text, level, name))

    def run_listing(self, listing: RunListing) -> None:
        """The program's steps (when they change) or a Hanoi run's blocks and bases (when it starts)."""
        self.bus.publish(RUN_LISTING, listing)

    # ------------------------------------------------------------ recording
    def start_recording(self, record_dir: Path | None, port: str,
                        on_error: Callable[[str], None] | None = None) -> list[str]:
        """Start recording into `record_dir` (None: the user data folder); returns notices.

        `on_error(text)`: a write failed (a full disk), told in the recorder's thread."""
        folder = record_dir or default_record_dir()
        try:
            self.recording = start_session_recording(
                folder, self.bus, self.config, SessionInfo(self.protocol, port, "app"), on_error=on_error
            )
        except RecordingError as exc:
            self.recording = None
            return [f"not recording: {exc}"]
        notes = [result.describe() for result in self.recording.recovered]
        notes += [f"could not recover: {problem}" for problem in self.recording.problems]
        return notes

    @property
    def recording_path(self) -> Path | None:
        if self.recording is None or not self.recording.active:
            return None
        return self.recording.path

    def stop_recording(self) -> Path | None:
        """Finish the recording; its path (None: nothing recorded). RecordingError if it cannot be finished."""
        if self.recording is None:
            return None
        recording, self.recording = self.recording, None
        return recording.stop()

    def finish_recording(self) -> tuple[Path | None, str]:
        """`stop_recording`, never raising: (the finished file or None, what went wrong or "")."""
        problem = self.recording.problem if self.recording is not None else ""
        try:
            path = self.stop_recording()
        except RecordingError as exc:
            return None, str(exc)
        if problem and path is not None:
            return path, stopped_early_text(path, problem)
        return path, ""


def stopped_early_text(path: Path, problem: str) -> str:
    """What the app and the CLI say of a recording a failed write ended.

    >>> stopped_early_text(Path("/r/s.mcap"), "disk full (No space left on device)")
    'the recording stopped early: disk full (No space left on device); /r/s.mcap holds what was written before'
    """
    return f"the recording stopped early: {problem}; {path} holds what was written before"


def recorded_service(controller, config: RobotConfig, protocol: str, source: str,
                     poll_s: float = 0.05) -> tuple[SessionBus, RobotService]:
    """A headless command's session: a bus that records the controller's line exchanges
    (as `source`) and a robot service publishing its snapshots on it (not started)."""
    session = SessionBus(config, protocol)
    session.command_source = source
    line = getattr(controller, "line", None)
    if line is not None:
        line.on_exchange = session.command
    service = RobotService(controller, config, poll_s=poll_s)
    service.add_listener(session.robot_event)
    return session, service
