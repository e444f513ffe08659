"""The panes of the app, in tab order. A new pane is one entry here.

Each pane is a widget made by `factory(app)`. The shell passes robot
snapshots down to every pane that has `show_snapshot(snapshot)`; panes post
their requests up as messages, or call the app's robot actions.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from textual.widget import Widget

if TYPE_CHECKING:
    from app.rhino_app import RhinoLabApp


@dataclass(frozen=True)
class PaneSpec:
    pane_id: str
    title: str
    factory: Callable[[RhinoLabApp], Widget]
    focus: str | None = None  # a selector to focus when the pane is shown; None: the pane


def _pendant(app: RhinoLabApp) -> Widget:
    from app.panes.pendant import PendantPane

    return PendantPane(app.arm, id="pendant-pane")


def _kinematics(app: RhinoLabApp) -> Widget:
    from app.panes.kinematics import KinematicsPane

    return KinematicsPane(app.arm, id="kinematics-pane")


def _vision(app: RhinoLabApp) -> Widget:
    from app.panes.vision import VisionPane

    return VisionPane(id="vision-pane")


def _hanoi(app: RhinoLabApp) -> Widget:
    from app.panes.hanoi import HanoiPane

    return HanoiPane(app, id="hanoi-pane")


def _log(app: RhinoLabApp) -> Widget:
    from textual.widgets import RichLog

    return RichLog(id="log-pane", markup=True, wrap=True, max_lines=5000)


PANES: list[PaneSpec] = [
    PaneSpec("pendant", "Pendant", _pendant),
    PaneSpec("kinematics", "Kinematics", _kinematics, focus="#fk-t1"),
    PaneSpec("vision", "Vision", _vision),
    PaneSpec("hanoi", "Hanoi", _hanoi, focus="#hanoi-from"),
    PaneSpec("log", "Log", _log),
]
