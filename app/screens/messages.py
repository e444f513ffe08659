"""The messages the main screen gets from threads (and the one it sends up to the app).

`post_message` is thread-safe: the robot service, the program player, the
Hanoi runner and the camera post these, and the handlers run on the UI thread.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from textual.message import Message

from rhino.tasks.hanoi_runner import HanoiRunState
from rhino.tasks.player import PlayerState
from rhino.tasks.service import ActionEvent, RobotSnapshot


@dataclass
class RobotUpdate(Message):
    """A snapshot from the robot service thread."""

    snapshot: RobotSnapshot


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
class PlayerUpdate(Message):
    """The program player's state changed (its thread, or the UI thread for pause)."""

    state: PlayerState


@dataclass
class CalibrationChanged(Message):
    """A wizard saved a calibration into `path`: the main screen puts it in use (and publishes it)."""

    calibration: object  # vision.calibration.file.Calibration
    path: Path
