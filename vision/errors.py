"""Errors of the vision package: each message says what was wrong and what to do."""

from __future__ import annotations

from rhino.errors import RhinoError


class VisionError(RhinoError):
    """Bad input to the vision pipeline or a camera source (unreadable file, no camera, ...).

    A subclass of `RhinoError`, so the CLI and the app report it like every
    other domain error: a message, never a traceback.
    """
