"""The main screen's panes: composed at start, or when first shown (a mixin).

Kinematics and Hanoi are 92 of the first screen's 163 widgets, and neither is
shown at start: composing them cost about half of the first screen's mount. A
pane whose spec says `built_at_start=False` (app/panes/registry.py) gets an
empty tab; it is composed when its tab is first shown, or at the first idle
moment after the first screen (`build_hidden_panes`), whichever comes first.

Until then it is not in `panes` and `built_pane` gives None, so the redraw and
the routes skip it. Once composed it is shown what it would show had it been
there from the start: the newest snapshot, its own state (live: recorded, as
every pane's at start), and in a replay or a station watched what the bus said
of it (`FollowedPanes.pane_built`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, TypeVar

from textual.app import ComposeResult
from textual.widgets import TabbedContent, TabPane

from app.panes.base import Pane
from app.panes.registry import PANES, PaneSpec

if TYPE_CHECKING:
    from textual.widget import AwaitMount

    from app.lab.robot_link import RobotLink
    from app.lab.session import LabSession
    from app.screens.followed_panes import FollowedPanes

AnyPane = TypeVar("AnyPane", bound=Pane)


def pane_spec(pane_id: str) -> PaneSpec | None:
    return next((spec for spec in PANES if spec.pane_id == pane_id), None)


class PaneRoutes:
    """For `MainScreen`: reads only what it declares, and textual's `Screen`."""

    lab: LabSession
    robot: RobotLink
    panes: list[Pane]
    followed: FollowedPanes | None
    pane_mounts: dict[str, AwaitMount]
    focus_pane: Callable[[str], None]

    def compose_panes(self) -> ComposeResult:
        with TabbedContent(id="panes", initial=PANES[0].pane_id):
            for number, spec in enumerate(PANES, start=1):
                with TabPane(f"{spec.title} (F{number})", id=spec.pane_id):
                    if spec.built_at_start:
                        pane = spec.factory(self.robot.arm)
                        self.panes.append(pane)
                        yield pane

    def built_pane(self, kind: type[AnyPane]) -> AnyPane | None:
        """The pane of this class once composed; None before (its tab not shown yet)."""
        return next((pane for pane in self.panes if isinstance(pane, kind)), None)

    def build_pane(self, pane_id: str, focus: bool = False) -> None:
        """Compose the pane of this tab unless it is (or is being). The pane is in the DOM at once;
        its widgets are composed before the screen handles its next message (`_pane_mounted`),
        so a test's or a key's next step finds them."""
        spec = pane_spec(pane_id)
        if spec is None or spec.built_at_start:
            return
        if pane_id in self.pane_mounts:
            if focus:
                self.call_later(self._focus_when_built, pane_id)
            return
        pane = spec.factory(self.robot.arm)
        self.pane_mounts[pane_id] = self.query_one(f"#{pane_id}", TabPane).mount(pane)
        self.call_later(self._pane_mounted, pane_id, pane, focus)

    async def _pane_mounted(self, pane_id: str, pane: Pane, focus: bool) -> None:
        await self.pane_mounts[pane_id]
        if not self.is_running or not pane.is_mounted:
            return  # the app closed meanwhile
        order = [spec.pane_id for spec in PANES]
        self.panes.append(pane)
        self.panes.sort(key=lambda p: order.index((p.parent.id if p.parent else None) or ""))
        if self.robot.latest is not None:
            pane.show_snapshot(self.robot.latest)
        if self.followed is not None:
            self.followed.pane_built(pane)
        else:
            pane.state_changed()  # recorded as at start: a replay seeks back to it
        if focus:
            await self._focus_when_built(pane_id)

    async def _focus_when_built(self, pane_id: str) -> None:
        await self.pane_mounts[pane_id]
        if self.is_running and self.query_one(TabbedContent).active == pane_id:
            self.focus_pane(pane_id)

    def pane_ready(self, pane_id: str) -> bool:
        """Composed (at start, or since its tab was shown)."""
        spec = pane_spec(pane_id)
        return spec is not None and (spec.built_at_start or any(p.parent and p.parent.id == pane_id
                                                                for p in self.panes))

    def build_hidden_panes(self) -> None:
        """After the first screen (`call_after_refresh` from the screen's mount): the panes not
        composed yet, so a pane shown later is there at once; a key pressed meanwhile waits for them."""
        for spec in PANES:
            if not spec.built_at_start and self.is_running:
                self.build_pane(spec.pane_id)
