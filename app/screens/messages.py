"""The messages the main screen gets from threads (and the one it sends up to the app).

`post_message` is thread-safe: the robot service, the program player, the
Hanoi runner and the camera post these, and the handlers run on the UI thread.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from textual.message import Message

from rhino.tasks.hanoi_runner import HanoiRunState
from rhino.tasks.player import PlayerState
from rhino.tasks.service import ActionEvent, RobotSnapshot
from rhino.topics.bus import Envelope

if TYPE_CHECKING:
    from app.lab.replay_feeds import ReplayState


@dataclass
class RobotUpdate(Message):
    """A snapshot from the robot service thread."""

    snapshot: RobotSnapshot


@dataclass
class ReplayFeed(Message):
    """A replayed message a pane follows (`app/lab/replay_feeds.py`), from the replay's thread."""

    envelope: Envelope


@dataclass
class ReplayRebuild(Message):
    """A replay seeked: the panes are rebuilt from the state at the new playhead
    (an `app.lab.replay_feeds.ReplayState`)."""

    state: ReplayState


@dataclass
class RobotEvent(Message):
    """An action event from the robot service thread."""

    event: ActionEvent


@dataclass
class HanoiStateChanged(Message):
    """The Hanoi runner's state changed (its thread, or the UI thread for pause)."""

    state: HanoiRunState


@dataclass
class CameraUpdate(Message):
    """The camera thread has a new result waiting (take it from the worker)."""


@dataclass
class CameraProblem(Message):
    """The camera could not be opened or read, or its frames ended."""

    text: str


@dataclass
class RecordingFinished(Message):
    """Up to the app: the session's recording is complete in `path`."""

    path: Path


@dataclass
class ReplayBadMessage(Message):
    """The replay's thread skipped a recorded message that does not decode (`text` says why)."""

    topic: str
    text: str


@dataclass
class RecordingFailed(Message):
    """The recorder's thread: a write failed (`text`: "disk full (...)"); the recording stopped."""

    text: str


@dataclass
class ProgramLoaded(Message):
    """A program file read on its thread (app/screens/program_routes.py): the program and
    its listing, or (program None) the reason it could not be read."""

    path: Path
    program: object | None  # a rhino.tasks.program.Program
    listing: object | None  # its rhino.topics.messages.RunListing
    problem: str = ""


@dataclass
class PlayerUpdate(Message):
    """The program player's state changed (its thread, or the UI thread for pause)."""

    state: PlayerState


@dataclass
class CalibrationChanged(Message):
    """Put a new calibration in use: record it, show it, map with it.

    Post it to the main screen (`app.main_screen.post_message(...)`); `calibration`
    is a `vision.calibration.file.Calibration`, `path` the file it was saved to (or None).
    (A wizard, which has the session only, calls `CalibrationSession.use` itself.)
    """

    calibration: object
    path: Path | None = None


@dataclass
class CalibrationInUse(Message):
    """The session's calibration changed (`CalibrationSession.use`, heard by the main screen): show it."""

    path: Path | None = None


@dataclass
class LogLineAdded(Message):
    """A line of the activity log added off the UI thread: the Log pane writes it there."""

    line: str


@dataclass
class PickPlaceUpdate(Message):
    """The pick-and-place run's progress (its thread), a `rhino.tasks.run.RunProgress`."""

    progress: object


@dataclass
class PickPlaceAnswer(Message):
    """The motion side's outcome of a request (from the bus: `/rhino/pick_place`)."""

    outcome: object
