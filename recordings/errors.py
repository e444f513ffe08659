"""Errors of the recordings package: each message names the file and what is wrong."""

from __future__ import annotations

from rhino.errors import RhinoError


class RecordingError(RhinoError):
    """A recording cannot be read, written or recovered; the message says why."""


class NotRecoverableError(RecordingError):
    """A file holds nothing that recovery could save (empty, not MCAP, no complete message)."""


class RecordingNameTaken(RecordingError):
    """The file (or its `.part`) appeared between choosing its name and creating it: another
    process started a recording of the same second in the same folder."""
