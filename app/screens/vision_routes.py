"""The main screen's vision routing (labs 5 and 6): the camera, the calibration, pick and place.

A mixin of `MainScreen` (plain `on_...` handlers, found along the MRO), so
the screen's own module stays small. What it routes:

- The camera (`start_camera`): a worker thread that runs while the Vision
  pane is shown; its results and problems come back as messages, the
  pane's controls go to it (`VisionControl`).
- At start (`start_vision`): the calibration file is loaded (a bad one is
  not fatal: the Vision pane says what is wrong), published on the bus for
  the recording, shown in the pane and given to the camera (world points in
  `/vision/objects`); the motion side (`PickPlace`, in the robot link) is
  opened on the bus.
- `CalibrationChanged` (posted to the screen) puts a new calibration in use;
  a wizard (which holds the session, not the screen) does it with
  `CalibrationSession.use`; either way the session's calibration listener
  posts `CalibrationInUse`, and it is shown and mapped with as at start.
- `PickPlaceAsk` from the pane (pixels): the pixel becomes a world point
  with the calibration and is published as a `PickPlaceRequest` on
  `/vision/pick_place` (lab 6.4.3 step 1); the motion side, subscribed,
  checks and runs it and publishes each outcome on `/rhino/pick_place`,
  which comes back here (`PickPlaceAnswer`) for the pane and the log.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from textual.widgets import TabbedContent

from app.lab.session import Refused
from app.panes.vision import VisionControl, VisionPane
from app.panes.vision_pick import PickPlaceAsk, PickPlaceControl
from app.safe_text import shown, shown_name
from app.screens.messages import (
    CalibrationChanged,
    CalibrationInUse,
    CameraProblem,
    CameraUpdate,
    PickPlaceAnswer,
    PickPlaceUpdate,
)
from rhino.errors import RhinoError
from rhino.text import visible_name
from rhino.topics.messages import PickPlaceOutcome
from vision.pick_rule import NotABlock

if TYPE_CHECKING:
    from app.lab.calibration_session import CalibrationSession
    from app.lab.camera import CameraWorker
    from app.lab.robot_link import RobotLink
    from app.lab.session import LabSession

# The pane's own keys (not the settings the calibration sets): in a replay they are the recorded ones.
REPLAY_SETTINGS = {"roi_rc", "color_mode", "threshold_mode", "objects", "min_area_px"}
REPLAY_SETTINGS_NOTE = ("this is a replay: the Vision pane shows the settings the session used "
                        "(noise threshold, ROI, modes); nothing changed")


class VisionRoutes:
    """Lab 6's handlers of `MainScreen`; see the module docstring. Reads only what it declares,
    and textual's `Screen` (`query_one`, `notify`, `post_message`, `app`, `is_running`)."""

    lab: LabSession
    robot: RobotLink
    calibration: CalibrationSession
    camera: CameraWorker | None
    log_line: Callable[..., None]
    notify_once: Callable[..., None]

    # ------------------------------------------------------------ the calibration
    def start_vision(self) -> None:
        """Load the calibration, record and show it, open the motion side of pick and place."""
        cal = self.calibration
        if self.lab.mode.follows_bus:  # the recorded calibration, at the playhead (the camera's)
            self.lab.open_pick_place()
            return
        cal.load()
        if cal.problem:
            self.log_line(f"[yellow]calibration: {shown(cal.problem)}[/]", "warning")
        elif cal.calibration is not None:
            self.log_line(f"calibration: {shown(cal.path)}")
        cal.publish()
        # Where there is no simulator, the camera checks a place (on the simulator its world does).
        self.lab.open_pick_place(self.lab.camera.open_place_view())
        self._show_calibration()

    def _show_calibration(self) -> None:
        cal = self.calibration
        pane = self.query_one(VisionPane)
        pane.block_size_cm = self.robot.config.scene.block_size_cm  # the blocks preset's size, in px
        pane.show_calibration(cal.calibration, cal.problem)
        self.lab.camera.map_with(cal.maps_world)
        self.robot.set_block_top(cal.block_top_cm)

    def on_calibration_changed(self, message: CalibrationChanged) -> None:
        self.calibration.use(message.calibration, message.path)

    def calibration_in_use(self, calibration: object, path: Path | None) -> None:
        """The session's calibration listener (on the thread that put it in use): a message."""
        self.post_message(CalibrationInUse(path))

    def on_calibration_in_use(self, message: CalibrationInUse) -> None:
        where = f" ({shown(message.path)})" if message.path else ""
        self.log_line(f"calibration: a new one is in use{where}")
        self._show_calibration()

    # ------------------------------------------------------------ the calibration wizards (lab 6)
    def action_open_wizard(self, which: str) -> None:
        """Push a wizard over this screen, handing it the session; the camera runs while it is open.

        A wizard's save puts the calibration in use at once (the wizard stays open for another
        try); its `dismiss` returns the file it last saved, or None."""
        if which == "world":
            from app.screens.world_wizard import WorldWizard as wizard
        else:
            from app.screens.intrinsics_wizard import IntrinsicsWizard as wizard
        self.lab.camera.follow(True)
        self.app.push_screen(wizard(self.lab), self._wizard_closed)

    def _wizard_closed(self, saved: Path | None) -> None:
        """The camera back to the pane shown (it rests unless that is the Vision pane)."""
        self.follow_camera_to_pane(self.query_one(TabbedContent).active)

    # ------------------------------------------------------------ pick and place
    def on_pick_place_ask(self, message: PickPlaceAsk) -> None:
        """A pixel of the pane becomes a request by the one rule (vision/pick_rule.py); published
        on `/vision/pick_place` (lab 6.4.3), the motion side, subscribed, checks and runs it."""
        pane = self.query_one(VisionPane)
        try:
            request = self.lab.pick_request_at_pixel(message.kind, message.row, message.col, message.objects,
                                                     message.object_id)
        except (Refused, NotABlock) as exc:
            pane.show_pick_message(str(exc))
            return
        pane.show_pick_message("")
        self.log_line(f"{request.kind} at pixel ({request.row:.1f}, {request.col:.1f}) = world "
                      f"({request.x_cm:.2f}, {request.y_cm:.2f}) cm")
        self.lab.submit_pick_place(request)

    def on_pick_place_answer(self, message: PickPlaceAnswer) -> None:
        outcome: PickPlaceOutcome = message.outcome
        if not self.is_running:
            return
        pane = self.query_one(VisionPane)
        if outcome.state == "refused":
            pane.show_pick_message(outcome.message)
            self.log_line(f"[yellow]{shown(outcome.message)}[/]", "warning")
        elif outcome.state in ("done", "failed", "stopped"):
            final = outcome.final_world_cm
            where = "" if final is None or outcome.kind != "pick" else (  # a place's message says where
                f"; the block is at ({final[0]:.2f}, {final[1]:.2f}, {final[2]:.2f}) cm (the simulator's truth)")
            self.log_line(f"{shown_name(outcome.kind)} {shown_name(outcome.state)}: {shown(outcome.message)}{where}")
            if outcome.state == "failed":
                self.notify_once(shown(outcome.message), title=f"{visible_name(outcome.kind)} failed", severity="error",
                                 timeout=8)  # a title is no markup

    def on_pick_place_update(self, message: PickPlaceUpdate) -> None:
        if not self.is_running:
            return
        holding = self.robot.pick_place is not None and self.robot.pick_place.holding
        self.query_one(VisionPane).show_pick_place(message.progress, holding)

    def on_pick_place_control(self, message: PickPlaceControl) -> None:
        problem = self.lab.pick_place_control(message.action)
        if problem:
            self.query_one(VisionPane).show_pick_message(problem)

    # ------------------------------------------------------------ the camera (labs 5 and 6)
    def start_camera(self) -> None:
        """The session's camera (app/lab/session_camera.py: live, a replay's frames, a station's
        thumbnails); the pane shows its source."""
        from vision.background import default_background_path

        pane = self.query_one(VisionPane)
        pane.load_saved_background(default_background_path())
        started = self.lab.camera.start(deliver=lambda: self.post_message(CameraUpdate()),
                                        problem=lambda text: self.post_message(CameraProblem(text)),
                                        on_rebuild=self._replay_camera_rebuilt)
        if started.missing:
            self.notify(shown(started.missing), title="replay", severity="warning", timeout=10)
        if started.problem:
            pane.set_source(started.description, None, False, False)
            pane.show_problem(started.problem)
            return
        if self.lab.mode.follows_bus:
            pane.block_size_cm = self.robot.config.scene.block_size_cm
        pane.set_source(started.description, started.roi_rc, started.roi_on, False)
        replay = self.lab.mode.replay
        if replay is not None:
            self._show_replay_calibration(replay.clock.position_ns)
        self.follow_camera_to_pane(self.query_one(TabbedContent).active)
        self.lab.camera.run()

    def _replay_camera_rebuilt(self, log_time_ns: int, has_frame: bool) -> None:
        """On the seeking (UI) thread, after a seek: the calibration there; no frame: none shown."""
        self._show_replay_calibration(log_time_ns)
        if not has_frame:
            self.query_one(VisionPane).clear_result()  # nothing recorded yet: no frame to show

    def _show_replay_calibration(self, log_time_ns: int) -> None:
        """In a replay: the calibration the session used at that time (recorded), not the user's."""
        pane = self.query_one(VisionPane)
        shape = None if pane.result is None else pane.result.gray.shape[:2]
        index = self.lab.camera.index
        if index is None:
            return
        calibration = index.calibration_at(log_time_ns, shape)
        if calibration is pane.calibration or (calibration is not None and calibration == pane.calibration):
            return
        self.lab.camera.use_recorded_calibration(calibration)
        pane.show_calibration(calibration)

    def stop_camera(self) -> None:
        self.lab.camera.stop()

    def follow_camera_to_pane(self, pane_id: str) -> None:
        """The camera runs while the Vision pane is shown, and rests otherwise."""
        self.lab.camera.follow(pane_id == "vision")

    def on_camera_update(self, message: CameraUpdate) -> None:
        if self.camera is None or not self.is_running:
            return
        item = self.camera.take()
        if item is None:
            return  # an earlier message already took it
        pane = self.query_one(VisionPane)
        if self.lab.camera.index is not None:  # a replay: the calibration of that frame
            self._show_replay_calibration(item.frame.t_ns + 1)
        pane.show_result(item.result, item.recorded)
        pane.show_stats(self.camera.stats().describe())

    def on_camera_problem(self, message: CameraProblem) -> None:
        text = message.text
        if not self.is_running:
            return
        self.query_one(VisionPane).show_problem(text)
        failed = text.startswith("no camera") or self.camera is None or not self.camera.running
        self.log_line(f"camera: {shown(text)}", "warning")  # it names the --camera source
        self.notify(shown(text), title="camera", severity="error" if failed else "warning", timeout=8)

    def on_vision_control(self, message: VisionControl) -> None:
        if self.camera is None:
            return
        pane = self.query_one(VisionPane)
        if self.lab.mode.kind == "replay" and pane.recorded is not None and pane.recorded.settings_recorded:
            # A replay shows the settings the session used: the pane goes back to them.
            if REPLAY_SETTINGS & set(message.changes):
                pane.show_problem(REPLAY_SETTINGS_NOTE)
            if pane.result is not None:
                pane.show_result(pane.result, pane.recorded)
            return
        try:
            self.camera.set_params(**message.changes)
        except RhinoError as exc:  # parameters the pipeline refuses: say so, the frames go on
            self.query_one(VisionPane).show_problem(f"vision: {exc} (nothing changed)")
