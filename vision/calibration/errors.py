"""The one error of calibration: input it cannot work with, and why."""

from __future__ import annotations

from rhino.errors import RhinoError


class CalibrationError(RhinoError):
    """Degenerate or malformed calibration input; the message says what is wrong and what is needed."""
