"""Typed errors of the robot model. Each message says what was wrong and what is expected."""

from __future__ import annotations


class RhinoError(Exception):
    """Base of every error the domain packages raise on bad input."""


class ConfigError(RhinoError):
    """A robot config file is missing, malformed or inconsistent."""


class RoboticaError(RhinoError):
    """A Robotica DH file has a line that cannot be read."""


class DHError(RhinoError):
    """A DH table cannot be used for the computation asked of it."""


class AngleRangeError(RhinoError):
    """A joint angle is outside the lab's input range."""


class JointLimitError(RhinoError):
    """A joint angle is outside the robot's configured limits."""


class UnreachableError(RhinoError):
    """An IK target cannot be reached by the arm."""


class OnBaseAxisError(UnreachableError):
    """An IK target lies on the waist axis, where theta1 is undefined."""
