"""Typed errors of the serial controllers. Bad bytes are shown as they came.

>>> str(ProtocolError("the F? answer is not a step count", b"\\x00"))
"the F? answer is not a step count (raw bytes: b'\\\\x00')"
"""

from __future__ import annotations

from rhino.errors import JointLimitError, RhinoError


class ControllerError(RhinoError):
    """Base of everything a controller driver raises."""


class ProtocolError(ControllerError):
    """A reply that is garbled, short or unexpected; `raw` holds the bytes."""

    def __init__(self, message: str, raw: bytes = b"") -> None:
        self.raw = bytes(raw)
        super().__init__(f"{message} (raw bytes: {self.raw!r})")


class Timeout(ControllerError):
    """No complete reply in time; `raw` holds whatever did come."""

    def __init__(self, message: str, raw: bytes = b"") -> None:
        self.raw = bytes(raw)
        super().__init__(f"{message} (raw bytes so far: {self.raw!r})")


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
