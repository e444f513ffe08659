"""What the app does with the camera: start it, pass its results to the Vision pane.

A mixin of `RhinoLabApp`, like `RobotActions`. The camera thread only posts
messages (`CameraUpdate`, `CameraProblem`); the handlers here run on the UI
thread, take the newest result and hand it to the pane.
"""

from __future__ import annotations

from dataclasses import dataclass

from textual.message import Message

from app.camera import NO_CAMERA, CameraWorker, camera_plan
from app.panes.vision import VisionControl, VisionPane
from vision.pipeline import VisionParams


@dataclass
class CameraUpdate(Message):
    """The camera thread has a new result waiting (take it from the worker)."""


@dataclass
class CameraProblem(Message):
    """The camera could not be opened or read, or its frames ended."""

    text: str


class VisionActions:
    """Mixed into the App: needs `settings`, `config`, `controller`, `session`, `notify`."""

    camera: CameraWorker | None = None

    def start_camera(self) -> None:
        pane = self.query_one(VisionPane)
        spec = self.settings.camera
        if spec in NO_CAMERA:
            pane.set_source("no camera", None, False, False)
            pane.show_problem("the camera is off (--camera off)")
            return
        plan = camera_plan(spec, getattr(self.controller, "simulator", None), self.config)
        roi_on = plan.board_roi_rc is not None
        self.camera = CameraWorker(
            plan.open,
            self.session.bus,
            deliver=lambda: self.post_message(CameraUpdate()),
            problem=lambda text: self.post_message(CameraProblem(text)),
            params=VisionParams(roi_rc=plan.board_roi_rc if roi_on else None),
        )
        pane.set_source(plan.description, plan.board_roi_rc, roi_on, False)
        self.follow_camera_to_pane(self.query_one("#panes").active)
        self.camera.start()

    def follow_camera_to_pane(self, pane_id: str) -> None:
        """The camera runs while the Vision pane is shown, and rests otherwise."""
        if self.camera is None:
            return
        if pane_id == "vision":
            self.camera.resume()
        else:
            self.camera.pause()

    def stop_camera(self) -> None:
        if self.camera is not None:
            self.camera.stop()

    # Handlers by name (on_<message>): @on in a mixin is not seen by Textual.
    def on_camera_update(self, message: CameraUpdate) -> None:
        if self.camera is None or not self.is_running:
            return
        item = self.camera.take()
        if item is None:
            return  # an earlier message already took it
        pane = self.screen_stack[0].query_one(VisionPane)
        pane.show_result(item.result)
        pane.show_stats(self.camera.stats().describe())

    def on_camera_problem(self, message: CameraProblem) -> None:
        text = message.text
        if not self.is_running:
            return
        self.screen_stack[0].query_one(VisionPane).show_problem(text)
        failed = text.startswith("no camera") or self.camera is None or not self.camera.running
        self.log_line(f"camera: {text}", "warning")
        self.notify(text, title="camera", severity="error" if failed else "warning", timeout=8)

    def on_vision_control(self, message: VisionControl) -> None:
        if self.camera is not None:
            self.camera.set_params(**message.changes)
