"""The main screen's Tower of Hanoi handlers (lab 2): run, reset the scene, pause/resume/stop, teach (a mixin).

The pane posts what the student asks; these check that the arm is free, start the
runner on its thread and show its progress (`HanoiStateChanged`, posted from there).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from app.lab.session import Refused
from app.panes.hanoi import RUN_IS_ON, HanoiPane
from app.panes.hanoi_art import describe_towers
from app.screens.messages import HanoiStateChanged

if TYPE_CHECKING:
    from app.lab.robot_link import RobotLink
    from app.lab.session import LabSession


class HanoiRoutes:
    """For `MainScreen`: the session's Hanoi commands. Reads only what it declares, and textual's `Screen`."""

    lab: LabSession
    robot: RobotLink
    log_line: Callable[..., None]

    def on_hanoi_pane_run(self, message: HanoiPane.Run) -> None:
        pane = self.query_one(HanoiPane)
        if self.robot.hanoi_running:
            pane.refuse(RUN_IS_ON)
            return
        try:  # the session records the run's listing, and each state as it comes (HanoiStateChanged)
            runner = self.lab.prepare_hanoi(message.positions, message.blocks, message.start, message.dest,
                                            towers=message.towers)
        except Refused as exc:
            pane.refuse(str(exc))
            return
        pane.show_run(runner.plan, runner.state)
        origin = (f"from the towers as they stand ({describe_towers(message.towers)})"
                  if message.towers is not None else f"from base {message.start}")
        self.log_line(f"hanoi: {len(runner.plan)} moves, {message.blocks} blocks "
                      f"{origin} to base {message.dest}")
        runner.start()

    def on_hanoi_pane_reset_scene(self, message: HanoiPane.ResetScene) -> None:
        pane = self.query_one(HanoiPane)
        problem = self.lab.reset_scene(message.start, message.blocks)
        if problem:
            pane.refuse(problem)
            return
        self.log_line(f"hanoi: scene reset: {message.blocks} blocks at base {message.start}")
        pane.scene_was_reset(message.start, message.blocks)

    def on_hanoi_state_changed(self, message: HanoiStateChanged) -> None:
        state = message.state
        self.query_one(HanoiPane).show_state(state)
        if state.finished:
            self.log_line(f"hanoi: {state.message}")

    def on_hanoi_pane_control(self, message: HanoiPane.Control) -> None:
        problem = self.robot.hanoi_control(message.action)
        if problem:
            self.query_one(HanoiPane).refuse(problem)

    def on_hanoi_pane_teach(self, message: HanoiPane.Teach) -> None:
        pane = self.query_one(HanoiPane)
        snap = self.robot.latest
        if snap is None:
            pane.refuse("teach: no counts from the controller yet")
            return
        pane.teach_at(message.base, message.level, dict(snap.status.counts))
