"""Typed errors of the serial controllers. Bad bytes are shown as they came, cut short.

>>> str(ProtocolError("the F? answer is not a step count", b"\\x00"))
"the F? answer is not a step count (raw bytes: b'\\\\x00')"
>>> show_bytes(b"x" * 100)
"b'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx'... (the first 40 of 100 bytes)"
"""

from __future__ import annotations

from rhino.errors import JointLimitError, RhinoError

# Bytes shown in a message: enough to recognise noise, short enough to read.
SHOWN_BYTES = 40


def show_bytes(raw: bytes, limit: int = SHOWN_BYTES) -> str:
    """`raw` repr'd, only its first `limit` bytes when it is longer (with the count)."""
    if len(raw) <= limit:
        return repr(bytes(raw))
    return f"{bytes(raw[:limit])!r}... (the first {limit} of {len(raw)} bytes)"


class ControllerError(RhinoError):
    """Base of everything a controller driver raises."""


class ProtocolError(ControllerError):
    """A reply that is garbled, short or unexpected; `raw` holds the bytes."""

    def __init__(self, message: str, raw: bytes = b"") -> None:
        self.raw = bytes(raw)
        super().__init__(f"{message} (raw bytes: {show_bytes(self.raw)})")


class Timeout(ControllerError):
    """No complete reply in time; `raw` holds whatever did come."""

    def __init__(self, message: str, raw: bytes = b"") -> None:
        self.raw = bytes(raw)
        super().__init__(f"{message} (raw bytes so far: {show_bytes(self.raw)})")


class DeviceLost(ControllerError):
    """The port went away (unplugged, pty closed); reconnect to go on."""


class LimitRefused(ControllerError, JointLimitError):
    """A command would take a joint beyond its configured limit; nothing was sent."""


class MotorStalled(ControllerError):
    """A motor stopped short of its target (a collision, or a jam)."""

    def __init__(self, motors: tuple[str, ...], message: str) -> None:
        self.motors = motors
        super().__init__(message)


class Stopped(ControllerError):
    """`stop()` halted the motors before the action finished (a sequence should end here)."""
