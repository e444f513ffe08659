"""The world wizard's automatic calibration: the arm moves a block, the camera finds it, the fit runs.

`AutoRun` starts `vision.calibration.auto.AutoCalibration` on a worker thread
(the arm's moves block for seconds). The thread never touches a widget: its
progress and its end are messages posted to the wizard (`post_message` is
thread-safe). `stop()` (escape in the wizard, or the e-stop) halts the arm.
The camera frames it looks at come from the bus, each one newer than the move.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

from textual.message import Message

from rhino.errors import RhinoError
from rhino.topics.bus import CAMERA_IMAGE, Bus

FRAME_TIMEOUT_S = 3.0


@dataclass
class AutoProgress(Message):
    text: str


@dataclass
class AutoDone(Message):
    fit: object | None  # WorldFit
    problem: str = ""


def next_frame(bus: Bus, timeout_s: float = FRAME_TIMEOUT_S):
    """A camera frame read wholly after this call (any thread but the camera's).

    The first frame published after the call may have been rendered before it
    (the arm still moving in it); the second one was not.
    """
    from vision.errors import VisionError

    got: list = []
    arrived = threading.Event()

    def on_frame(envelope) -> None:
        got.append(envelope.message.image_bgr)
        if len(got) == 2:
            arrived.set()

    with bus.subscribe(CAMERA_IMAGE, on_frame):
        if not arrived.wait(timeout_s):
            raise VisionError(f"no camera frame in {timeout_s:g} s: is the camera on (--camera)?")
    return got[1]


class AutoRun:
    """One automatic calibration at a time, for a wizard (see the module docstring)."""

    def __init__(self, wizard) -> None:
        self.wizard = wizard
        self._calibration = None
        self._thread: threading.Thread | None = None
        self._stopped = threading.Event()

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def problem(self) -> str | None:
        """Why it cannot start now, or None."""
        lab = self.wizard.lab
        if self.running:
            return "the automatic calibration is already running (escape stops it)"
        mode = lab.mode
        if mode.kind == "replay":
            return "a replay cannot move the arm: the automatic calibration needs the robot"
        if mode.remote is not None:
            return f"{mode.remote.refusal()}: the automatic calibration needs the robot here"
        if lab.robot.service.estopped:
            return "the e-stop is on: clear it (ctrl+r) first"
        if lab.robot.hanoi_running:
            return "the Tower of Hanoi is running: stop it first"
        if lab.programs.player_state is not None and lab.programs.player_state.state in ("running", "paused"):
            return "a program is running: stop it first (escape on the Pendant pane)"
        if lab.camera.worker is None:
            return "the camera is off (--camera off): the automatic calibration needs it"
        if self.wizard.frame is None:
            return "no camera frame yet"
        return None

    def start(self) -> None:
        problem = self.problem()
        if problem:
            self.wizard.notify(f"automatic calibration: {problem}", severity="warning")
            return
        self._stopped.clear()
        self._thread = threading.Thread(target=self._run, name="auto-calibration", daemon=True)
        self._thread.start()
        self.wizard.post_message(AutoProgress("automatic calibration: starting (escape stops)"))

    def stop(self) -> None:
        self._stopped.set()
        if self._calibration is not None:
            self._calibration.stop()

    def _run(self) -> None:
        from vision.calibration.auto import (
            AutoCalibration,
            MovedBlockLocator,
            default_points_world_cm,
            vision_centroids,
        )

        wizard = self.wizard
        lab = wizard.lab
        scene = lab.robot.config.scene
        bus = lab.bus
        start = tuple(scene.single_blocks_world_cm[0])
        # The other blocks, where the simulator knows them (the spots must keep clear of them).
        truth = lab.robot.latest.truth if lab.robot.latest is not None else None
        occupied = [tuple(b.position_world_cm[:2]) for b in getattr(truth, "blocks", ())
                    if math.dist(b.position_world_cm[:2], start) > 1.0]
        pick_place, own = self._pick_place()
        try:
            locate = MovedBlockLocator(vision_centroids(lambda: next_frame(bus)))
            self._calibration = AutoCalibration(
                pick_place, locate, start, default_points_world_cm(), wizard.frame.rows_px,
                wizard.frame.cols_px, occupied_world_cm=occupied,
                on_progress=lambda p: wizard.post_message(AutoProgress(f"automatic calibration: {p.message}")),
            )
            if self._stopped.is_set():
                raise RhinoError("stopped before the arm moved")
            result = self._calibration.run()
        except (RhinoError, OSError) as exc:
            wizard.post_message(AutoDone(None, str(exc)))
            return
        finally:
            if own:
                pick_place.close()
        wizard.post_message(AutoDone(result.fit))

    def _pick_place(self):
        """(the session's pick and place, False), or one of its own that hears no clicks (True)."""
        lab = self.wizard.lab
        # The session's (app.robot_link): a click in the Vision pane meanwhile is refused as
        # "already running" instead of starting a second run on the arm.
        shared = lab.robot.pick_place
        if shared is not None:
            return shared, False
        from rhino.tasks.pick_place import PickPlace

        robot = lab.robot
        return PickPlace(robot.service, robot.config, lab.bus, subscribe=False), True
