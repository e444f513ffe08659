"""The classroom's Textual screen (issue 17): a tile a station, and the remote e-stop."""

from app.classroom.screen import ClassroomApp

__all__ = ["ClassroomApp"]
