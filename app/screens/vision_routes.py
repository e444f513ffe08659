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
- `CalibrationChanged` (a wizard made one): the same again with the new one.
- `PickPlaceAsk` from the pane (pixels): the pixel becomes a world point
  with the calibration and is published as a `PickPlaceRequest` on
  `/vision/pick_place` (lab 6.4.3 step 1); the motion side, subscribed,
  checks and runs it and publishes each outcome on `/rhino/pick_place`,
  which comes back here (`PickPlaceAnswer`) for the pane and the log.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

from textual.widgets import TabbedContent

from app.lab.camera import NO_CAMERA, CameraWorker, camera_plan
from app.lab.place_camera import CameraPlaceView
from app.panes.vision import VisionControl, VisionPane
from app.panes.vision_pick import PickPlaceAsk, PickPlaceControl
from app.safe_text import shown, shown_name
from app.screens.messages import (
    CalibrationChanged,
    CameraProblem,
    CameraUpdate,
    PickPlaceAnswer,
    PickPlaceUpdate,
)
from rhino.errors import RhinoError
from rhino.tasks.pick_checks import level_under
from rhino.text import visible_name
from rhino.topics.bus import CAMERA_IMAGE, PICK_PLACE_OUTCOME, PICK_PLACE_REQUEST, VISION_OBJECTS
from rhino.topics.messages import PickPlaceOutcome, PickPlaceRequest
from vision.pipeline import VisionParams

REPLAY_REFUSAL = "{kind} refused: this is a replay, there is no robot to move (nothing sent)"
# The pane's own keys (not the settings the calibration sets): in a replay they are the recorded ones.
REPLAY_SETTINGS = {"roi_rc", "color_mode", "threshold_mode", "objects", "min_area_px"}
REPLAY_SETTINGS_NOTE = ("this is a replay: the Vision pane shows the settings the session used "
                        "(noise threshold, ROI, modes); nothing changed")

Point = tuple[float, float]


def pick_place_request(
    ask: PickPlaceAsk,
    to_world: Callable[[float, float], Point],
    carried_xy_cm: Point | None = None,
    block_size_cm: float = 0.0,
) -> PickPlaceRequest:
    """The bus request for a click: its world point and the other blocks' world centres.

    While a block is carried (`carried_xy_cm`, the tool's world x, y), what the
    camera sees there is that block and the gripper, not a block on the table:
    it is left out of the occupied spots.

    >>> ask = PickPlaceAsk("place", 100.0, 200.0, None, ((10.0, 20.0), (50.0, 60.0)))
    >>> req = pick_place_request(ask, lambda r, c: (r / 10, c / 10), carried_xy_cm=(1.2, 2.0), block_size_cm=3.8)
    >>> req.x_cm, req.y_cm, req.occupied_world_cm
    (10.0, 20.0, ((5.0, 6.0),))
    """
    x_cm, y_cm = to_world(ask.row, ask.col)
    occupied: list[Point] = []
    for row, col in ask.others_rc:
        ox, oy = (float(v) for v in to_world(row, col))
        if carried_xy_cm is not None and math.hypot(ox - carried_xy_cm[0], oy - carried_xy_cm[1]) < block_size_cm:
            continue
        occupied.append((ox, oy))
    return PickPlaceRequest(ask.kind, float(x_cm), float(y_cm), float(ask.row), float(ask.col),
                            ask.object_id, tuple(occupied))


class VisionRoutes:
    """Lab 6's handlers of `MainScreen`; see the module docstring."""

    # ------------------------------------------------------------ the calibration
    def start_vision(self) -> None:
        """Load the calibration, record and show it, open the motion side of pick and place."""
        cal = self.calibration
        if self.robot.watched is not None:  # the recorded calibration, at the playhead (the camera's)
            self.robot.open_pick_place(cal.block_top_cm, self._arm_busy, self._pick_progress_from_thread)
            self._outcomes = self.session.bus.subscribe(PICK_PLACE_OUTCOME, self._pick_outcome_from_bus)
            return
        cal.load()
        if cal.problem:
            self.log_line(f"[yellow]calibration: {shown(cal.problem)}[/]", "warning")
        elif cal.calibration is not None:
            self.log_line(f"calibration: {shown(cal.path)}")
        cal.publish()
        # Where there is no simulator, the camera checks a place (on the simulator its world does).
        self._place_view = CameraPlaceView(self.session.bus, self.robot.config.scene.block_size_cm,
                                           self._camera_cannot_look)
        self.robot.open_pick_place(cal.block_top_cm, self._arm_busy, self._pick_progress_from_thread,
                                   self._place_view)
        self._outcomes = self.session.bus.subscribe(PICK_PLACE_OUTCOME, self._pick_outcome_from_bus)
        self._show_calibration()

    def _show_calibration(self) -> None:
        cal = self.calibration
        pane = self.query_one(VisionPane)
        pane.block_size_cm = self.robot.config.scene.block_size_cm  # the blocks preset's size, in px
        pane.show_calibration(cal.calibration, cal.problem)
        if self.camera is not None:
            self.camera.to_world = cal.image_to_world if cal.maps_world else None
        self.robot.set_block_top(cal.block_top_cm)

    def on_calibration_changed(self, message: CalibrationChanged) -> None:
        self.calibration.use(message.calibration, message.path)
        where = f" ({shown(message.path)})" if message.path else ""
        self.log_line(f"calibration: a new one is in use{where}")
        self._show_calibration()

    # ------------------------------------------------------------ the calibration wizards (lab 6)
    def action_open_wizard(self, which: str) -> None:
        """Push a wizard over this screen; the camera runs while it is open."""
        if which == "world":
            from app.screens.world_wizard import WorldWizard as wizard
        else:
            from app.screens.intrinsics_wizard import IntrinsicsWizard as wizard
        if self.camera is not None:
            self.camera.resume()
        self.app.push_screen(wizard(self), lambda _: self._follow_camera_to_pane(
            self.query_one(TabbedContent).active))

    # ------------------------------------------------------------ pick and place
    def _camera_cannot_look(self) -> str | None:
        """Why the camera cannot check a place now (on the run's thread), or None."""
        camera = self.camera
        if camera is None or not camera.running:
            return "the camera is off"
        if camera.to_world is None:
            return "no calibration maps the camera's pixels to the table"
        if not camera.active:
            return "the camera rests while the Vision pane is hidden"
        return None

    def _arm_busy(self) -> str | None:
        """Another run on the arm, by name (the motion side refuses a request meanwhile)."""
        return self.run_on_arm("a pick and place")

    def on_pick_place_ask(self, message: PickPlaceAsk) -> None:
        pane = self.query_one(VisionPane)
        if self.robot.remote is not None:
            pane.show_pick_message(f"{message.kind} refused: {self.robot.remote.refusal()}")
            return
        if self.robot.replay is not None or self.robot.pick_place is None:
            pane.show_pick_message(REPLAY_REFUSAL.format(kind=message.kind))
            return
        cal = self.calibration
        carried = None
        if self.robot.pick_place.holding and self.robot.latest is not None and self.robot.latest.pose:
            carried = tuple(self.robot.latest.pose.position_world_cm[:2])
        request = pick_place_request(message, cal.image_to_world, carried, self.robot.pick_place.block_size_cm)
        if request.kind == "pick":
            request = replace(request, level=self._level_at(request.x_cm, request.y_cm))
        pane.show_pick_message("")
        self.log_line(f"{request.kind} at pixel ({request.row:.1f}, {request.col:.1f}) = world "
                      f"({request.x_cm:.2f}, {request.y_cm:.2f}) cm")
        # Lab 6.4.3: the world point goes out on a topic; the motion side subscribes.
        self.session.bus.publish(PICK_PLACE_REQUEST, request)

    def _level_at(self, x_cm: float, y_cm: float) -> int:
        """The level of the block at (x, y): the top of the simulator's stack there (a camera
        sees every block top on one plane), else 1 (on the table)."""
        simulator = getattr(self.robot.controller, "simulator", None)
        if simulator is None:
            return 1
        level = level_under(simulator.ground_truth().blocks, x_cm, y_cm, self.robot.config.scene.block_size_cm)
        return level or 1

    def _pick_outcome_from_bus(self, envelope) -> None:
        """On the publisher's thread: hand the outcome to the UI thread."""
        self.post_message(PickPlaceAnswer(envelope.message))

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

    def _pick_progress_from_thread(self, progress) -> None:
        self.post_message(PickPlaceUpdate(progress))

    def on_pick_place_update(self, message: PickPlaceUpdate) -> None:
        if not self.is_running:
            return
        holding = self.robot.pick_place is not None and self.robot.pick_place.holding
        self.query_one(VisionPane).show_pick_place(message.progress, holding)

    def on_pick_place_control(self, message: PickPlaceControl) -> None:
        pp = self.robot.pick_place
        if pp is None or not pp.running:
            self.query_one(VisionPane).show_pick_message(f"nothing to {message.action}: no pick or place is running")
            return
        getattr(pp, message.action)()

    # ------------------------------------------------------------ the camera (labs 5 and 6)
    def start_camera(self) -> None:
        from vision.background import default_background_path

        pane = self.query_one(VisionPane)
        pane.load_saved_background(default_background_path())
        if self.robot.replay is not None:
            self._start_replay_camera(pane)
            return
        spec = self.robot.settings.camera
        if spec in NO_CAMERA:
            pane.set_source("no camera", None, False, False)
            pane.show_problem("the camera is off (--camera off)")
            return
        if self.robot.remote is not None:
            self.start_remote_camera(pane)  # the station's thumbnails (app/screens/remote_routes.py)
            return
        plan = camera_plan(spec, getattr(self.robot.controller, "simulator", None), self.robot.config)
        roi_on = plan.board_roi_rc is not None
        self.camera = CameraWorker(
            plan.open,
            self.session.bus,
            deliver=lambda: self.post_message(CameraUpdate()),
            problem=lambda text: self.post_message(CameraProblem(text)),
            params=VisionParams(roi_rc=plan.board_roi_rc if roi_on else None),
        )
        self.camera.source_label = plan.description
        pane.set_source(plan.description, plan.board_roi_rc, roi_on, False)
        self._follow_camera_to_pane(self.query_one(TabbedContent).active)
        self.camera.start()

    def _start_replay_camera(self, pane: VisionPane) -> None:
        """In a replay: the recorded frames with the recorded objects, settings and calibration
        (app/lab/replay_camera.py), never a live camera."""
        from app.lab.replay_camera import ReplayCameraWorker, ReplayFrameSource, VisionIndex
        from vision.sim_view import SimulatedView

        replay = self.robot.replay
        source = self._replay_frames = ReplayFrameSource()
        index = self._vision_index = VisionIndex(replay.path)
        if index.missing:
            self.notify(shown(index.missing), title="replay", severity="warning", timeout=10)
        # An older recording: a simulator session's camera looked at the board the robot config describes.
        roi = SimulatedView(None, self.robot.config).board_roi_rc() if replay.index.simulated else None
        bus = self.session.bus
        if index.has_objects:  # a frame is shown once its objects follow, as live
            self._replay_frame_subs = [
                bus.subscribe(CAMERA_IMAGE, lambda env: source.hold(env.message.image_bgr, env.log_time_ns)),
                bus.subscribe(VISION_OBJECTS, lambda env: source.put_held(env.message))]
        else:
            self._replay_frame_subs = [
                bus.subscribe(CAMERA_IMAGE, lambda env: source.put(env.message.image_bgr, env.log_time_ns))]

        def rebuild(state) -> None:  # on the seeking (UI) thread
            recorded = index.at(state.log_time_ns)
            self._show_replay_calibration(state.log_time_ns)
            source.take()  # a frame held from the old position is not the new one's
            if recorded is not None:
                source.put(recorded.image_bgr, recorded.log_time_ns, recorded.objects)
            else:
                pane.clear_result()  # nothing recorded yet: no frame to show

        replay.add_rebuild_listener(rebuild)
        self.camera = ReplayCameraWorker(
            source,
            deliver=lambda: self.post_message(CameraUpdate()),
            problem=lambda text: self.post_message(CameraProblem(text)),
            params=VisionParams(roi_rc=roi),
        )
        pane.block_size_cm = self.robot.config.scene.block_size_cm
        pane.set_source(index.first_source or source.description, roi, roi is not None, False)
        self._show_replay_calibration(replay.clock.position_ns)
        self._follow_camera_to_pane(self.query_one(TabbedContent).active)
        self.camera.start()

    def _show_replay_calibration(self, log_time_ns: int) -> None:
        """In a replay: the calibration the session used at that time (recorded), not the user's."""
        pane = self.query_one(VisionPane)
        shape = None if pane.result is None else pane.result.gray.shape[:2]
        calibration = self._vision_index.calibration_at(log_time_ns, shape)
        if calibration is pane.calibration or (calibration is not None and calibration == pane.calibration):
            return
        self.calibration.calibration = calibration  # shown, never published: the bus is the recording's
        self._replay_frames.intrinsics = None if calibration is None else calibration.intrinsics
        pane.show_calibration(calibration)

    def stop_camera(self) -> None:
        frames = getattr(self, "_replay_frames", None)
        if frames is not None:
            for sub in self._replay_frame_subs:
                sub.close()
            frames.close()  # its read() returns: the worker ends
            if self._vision_index is not None:  # None: a station watched (no recording)
                self._vision_index.close()
        if self.camera is not None:
            self.camera.stop()

    def _follow_camera_to_pane(self, pane_id: str) -> None:
        """The camera runs while the Vision pane is shown, and rests otherwise."""
        if self.camera is None:
            return
        if pane_id == "vision":
            self.camera.resume()
        else:
            self.camera.pause()

    def on_camera_update(self, message: CameraUpdate) -> None:
        if self.camera is None or not self.is_running:
            return
        item = self.camera.take()
        if item is None:
            return  # an earlier message already took it
        pane = self.query_one(VisionPane)
        if getattr(self, "_vision_index", None) is not None:  # a replay: the calibration of that frame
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
        if self.robot.replay is not None and pane.recorded is not None and pane.recorded.settings_recorded:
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
