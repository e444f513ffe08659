"""The session's camera: which worker runs (live, a replay's recorded frames, a station's
thumbnails), its start and stop, and the camera's check of a place.

A plain object (no textual). The worker posts through the two callbacks it is
started with (`deliver()`, `problem(text)`, both on the camera's thread); the
app turns them into messages. What the Vision pane shows of the source is
returned by `start` (`CameraStarted`) for the pane to show.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from app.lab.camera import NO_CAMERA, CameraWorker, camera_plan
from app.lab.place_camera import CameraPlaceView
from rhino.topics.bus import CAMERA_IMAGE, VISION_OBJECTS
from vision.pipeline import VisionParams

if TYPE_CHECKING:
    from app.lab.calibration_session import CalibrationSession
    from app.lab.modes import Mode
    from app.lab.replay_camera import ReplayFrameSource, VisionIndex
    from app.lab.replay_feeds import ReplayState
    from app.lab.robot_link import RobotLink
    from app.lab.settings import AppSettings
    from rhino.config import RobotConfig
    from rhino.topics.bus import Bus, Subscription
    from vision.calibration.file import Calibration

Roi = tuple[int, int, int, int]
Rebuilt = Callable[[int, bool], None]  # (log_time_ns, a recorded frame is there)


class CameraHost(Protocol):
    """What the camera reads of its session (`LabSession` has it)."""

    mode: Mode
    config: RobotConfig
    bus: Bus
    calibration: CalibrationSession
    robot: RobotLink

    @property
    def settings(self) -> AppSettings: ...


@dataclass(frozen=True)
class CameraStarted:
    """What the Vision pane shows of the camera started: its source's name and the board's ROI
    (`roi_on`: used from the start); `problem` when none runs (the camera is off)."""

    description: str
    roi_rc: Roi | None = None
    roi_on: bool = False
    problem: str = ""
    missing: str = ""  # a replay's recording lacks the vision topics: said once


class SessionCamera:
    """The camera of one `LabSession` (see the module docstring)."""

    def __init__(self, lab: CameraHost) -> None:
        self.lab = lab
        self.worker: CameraWorker | None = None
        self.frames: ReplayFrameSource | None = None  # a replay's or a station's frames, fed from the bus
        self.index: VisionIndex | None = None  # a replay's recorded vision, for a seek (None: live, a station)
        self._subscriptions: list[Subscription] = []
        self.place_view: CameraPlaceView | None = None

    # ------------------------------------------------------------ start and stop
    def start(self, deliver: Callable[[], None], problem: Callable[[str], None],
              on_rebuild: Rebuilt | None = None) -> CameraStarted:
        """Make the mode's camera (its thread starts with `run()`); `on_rebuild(log_time_ns, has_frame)`
        is told of a replay's seek (on the seeking thread) before the frame there is put in place."""
        lab = self.lab
        replay, remote = lab.mode.replay, lab.mode.remote
        if replay is not None:
            return self._start_replay(deliver, problem, on_rebuild)
        if lab.settings.camera in NO_CAMERA:
            return CameraStarted("no camera", problem="the camera is off (--camera off)")
        if remote is not None:
            return self._start_remote(deliver, problem, remote.name)
        plan = camera_plan(lab.settings.camera, getattr(lab.robot.controller, "simulator", None), lab.config)
        roi_on = plan.board_roi_rc is not None
        self.worker = CameraWorker(plan.open, lab.bus, deliver=deliver, problem=problem,
                                   params=VisionParams(roi_rc=plan.board_roi_rc if roi_on else None))
        self.worker.source_label = plan.description
        return CameraStarted(plan.description, plan.board_roi_rc, roi_on)

    def _start_replay(self, deliver: Callable[[], None], problem: Callable[[str], None],
                      on_rebuild: Rebuilt | None) -> CameraStarted:
        """The recorded frames with the recorded objects, settings and calibration
        (app/lab/replay_camera.py), never a live camera."""
        from app.lab.replay_camera import ReplayCameraWorker, ReplayFrameSource, VisionIndex
        from vision.sim_view import SimulatedView

        lab = self.lab
        replay = lab.mode.replay
        assert replay is not None
        source = self.frames = ReplayFrameSource()
        index = self.index = VisionIndex(replay.path)
        # An older recording: a simulator session's camera looked at the board the robot config describes.
        roi = SimulatedView(None, lab.config).board_roi_rc() if replay.index.simulated else None
        bus = lab.bus
        if index.has_objects:  # a frame is shown once its objects follow, as live
            self._subscriptions = [
                bus.subscribe(CAMERA_IMAGE, lambda env: source.hold(env.message.image_bgr, env.log_time_ns)),
                bus.subscribe(VISION_OBJECTS, lambda env: source.put_held(env.message))]
        else:
            self._subscriptions = [
                bus.subscribe(CAMERA_IMAGE, lambda env: source.put(env.message.image_bgr, env.log_time_ns))]

        def rebuild(state: ReplayState) -> None:  # on the seeking thread
            recorded = index.at(state.log_time_ns)
            if on_rebuild is not None:  # first: the calibration there (the frame's undistortion)
                on_rebuild(state.log_time_ns, recorded is not None)
            source.take()  # a frame held from the old position is not the new one's
            if recorded is not None:
                source.put(recorded.image_bgr, recorded.log_time_ns, recorded.objects)

        replay.add_rebuild_listener(rebuild)
        self.worker = ReplayCameraWorker(source, deliver=deliver, problem=problem, params=VisionParams(roi_rc=roi))
        return CameraStarted(index.first_source or source.description, roi, roi is not None,
                             missing=index.missing)

    def _start_remote(self, deliver: Callable[[], None], problem: Callable[[str], None], name: str) -> CameraStarted:
        """The station's thumbnails (2 Hz JPEG) through the replay's camera path, as they arrive."""
        from app.lab.replay_camera import ReplayCameraWorker, ReplayFrameSource

        source = self.frames = ReplayFrameSource()
        self._subscriptions = [self.lab.bus.subscribe(
            CAMERA_IMAGE, lambda env: source.put(env.message.image_bgr, env.log_time_ns))]
        self.worker = ReplayCameraWorker(source, deliver=deliver, problem=problem, params=VisionParams())
        return CameraStarted(f"{name}'s camera (thumbnails)")

    def run(self) -> None:
        """The worker's thread starts (after `start` and the pane's first look)."""
        if self.worker is not None:
            self.worker.start()

    def stop(self) -> None:
        for sub in self._subscriptions:
            sub.close()
        self._subscriptions = []
        if self.frames is not None:
            self.frames.close()  # its read() returns: the worker ends
        if self.index is not None:
            self.index.close()
            self.index = None
        if self.worker is not None:
            self.worker.stop()

    def follow(self, looked_at: bool) -> None:
        """The camera runs while someone looks (the Vision pane, a wizard), and rests otherwise."""
        if self.worker is None:
            return
        if looked_at:
            self.worker.resume()
        else:
            self.worker.pause()

    # ------------------------------------------------------------ the calibration it maps with
    def map_with(self, calibration_maps_world: bool) -> None:
        """The worker's world points (in `/vision/objects`) from the session's calibration."""
        if self.worker is not None:
            cal = self.lab.calibration
            self.worker.to_world = cal.image_to_world if calibration_maps_world else None

    def use_recorded_calibration(self, calibration: Calibration | None) -> None:
        """In a replay: the calibration the session used then (`index.calibration_at`), not the
        user's, is the session's from now on (shown, never published: the bus is the recording's)."""
        self.lab.calibration.calibration = calibration
        if self.frames is not None:
            self.frames.intrinsics = None if calibration is None else calibration.intrinsics

    # ------------------------------------------------------------ the camera's check of a place
    def open_place_view(self) -> CameraPlaceView:
        """Where there is no simulator, the camera checks a place (on the simulator its world does)."""
        self.place_view = CameraPlaceView(self.lab.bus, self.lab.config.scene.block_size_cm, self.cannot_look)
        return self.place_view

    def cannot_look(self) -> str | None:
        """Why the camera cannot check a place now (on the run's thread), or None."""
        camera = self.worker
        if camera is None or not camera.running:
            return "the camera is off"
        if camera.to_world is None:
            return "no calibration maps the camera's pixels to the table"
        if not camera.active:
            return "the camera rests while the Vision pane is hidden"
        return None
