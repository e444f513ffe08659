"""The panes of the app, in tab order. A new pane is one entry here.

Each pane is a `Pane` made by `factory(arm)` (the arm carries the robot
config). The main screen passes robot snapshots down to every pane
(`show_snapshot`); panes post their requests up as messages.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from app.panes.base import LogPane, Pane
from app.panes.hanoi import HanoiPane
from app.panes.kinematics import KinematicsPane
from app.panes.pendant import PendantPane
from app.panes.vision import VisionPane
from rhino.model.arm import Arm


@dataclass(frozen=True)
class PaneSpec:
    pane_id: str
    title: str
    factory: Callable[[Arm], Pane]
    focus: str | None = None  # a selector to focus when the pane is shown; None: the pane


PANES: list[PaneSpec] = [
    PaneSpec("pendant", "Pendant", lambda arm: PendantPane(arm, id="pendant-pane")),
    PaneSpec("kinematics", "Kinematics", lambda arm: KinematicsPane(arm, id="kinematics-pane"), focus="#fk-t1"),
    PaneSpec("vision", "Vision", lambda arm: VisionPane(arm.config.gripper, id="vision-pane")),
    PaneSpec("hanoi", "Hanoi", lambda arm: HanoiPane(arm.config, id="hanoi-pane"), focus="#hanoi-from"),
    PaneSpec("log", "Log", lambda arm: LogPane(id="log-pane")),
]
