"""The main screen's Tower of Hanoi handlers (lab 2): run, reset the scene, pause/resume/stop, teach (a mixin).

The pane posts what the student asks; these check that the arm is free, start the
runner on its thread and show its progress (`HanoiStateChanged`, posted from there).
"""

from __future__ import annotations

from app.panes.hanoi import RUN_IS_ON, HanoiPane
from app.panes.hanoi_art import describe_towers
from app.screens.messages import HanoiStateChanged
from rhino.tasks.hanoi_runner import PROGRAM_NAME as HANOI_NAME
from rhino.tasks.hanoi_runner import HanoiRunState
from rhino.topics.messages import RunListing


class HanoiRoutes:
    """For `MainScreen`: uses its robot link, session, `arm_busy` and `log_line`."""

    def on_hanoi_pane_run(self, message: HanoiPane.Run) -> None:
        pane = self.query_one(HanoiPane)
        if self.robot.hanoi_running:
            pane.refuse(RUN_IS_ON)
            return
        busy = self.arm_busy("the Tower of Hanoi")
        if busy:
            pane.refuse(busy)
            return
        runner = self.robot.start_hanoi(message.positions, message.blocks, message.start, message.dest,
                                        self._hanoi_state_from_thread, towers=message.towers)
        self.session.run_listing(RunListing("hanoi", HANOI_NAME, (), message.blocks, message.start, message.dest))
        pane.show_run(runner.plan, runner.state)
        origin = (f"from the towers as they stand ({describe_towers(message.towers)})"
                  if message.towers is not None else f"from base {message.start}")
        self.log_line(f"hanoi: {len(runner.plan)} moves, {message.blocks} blocks "
                      f"{origin} to base {message.dest}")
        runner.start()

    def on_hanoi_pane_reset_scene(self, message: HanoiPane.ResetScene) -> None:
        pane = self.query_one(HanoiPane)
        busy = self.arm_busy("the scene reset")
        problem = f"reset scene: {busy}" if busy else self.robot.reset_scene(message.start, message.blocks)
        if problem:
            pane.refuse(problem)
            return
        self.log_line(f"hanoi: scene reset: {message.blocks} blocks at base {message.start}")
        pane.scene_was_reset(message.start, message.blocks)

    def _hanoi_state_from_thread(self, state: HanoiRunState) -> None:
        """On the runner's thread: record it, then hand over to the UI thread."""
        self.session.program(state)
        # A message, not call_from_thread: pause() calls back on the UI thread itself.
        # (After the screen closed it is dropped: nothing left to show it on.)
        self.post_message(HanoiStateChanged(state))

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
