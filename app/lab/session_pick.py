"""The lab session's pick and place (lab 6.4.3): a pixel or a world point becomes a request by
the one rule (vision/pick_rule.py), published on `/vision/pick_place` for the motion side
(`PickPlace`, opened by `LabSession.open_pick_place`), and its outcome waited for.

`PickPlaceCommands` is the part of `LabSession` (app/lab/session.py) that does it; what it
reads of the session is declared below. Its events (`PickProgress`, `PickAnswer`) go out
through the session's listeners.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

from app.lab.calibration_session import CalibrationSession
from app.lab.modes import Mode, Refused
from app.lab.robot_link import RobotLink
from rhino.config import RobotConfig
from rhino.tasks.pick_checks import level_under
from rhino.tasks.run import RunProgress
from rhino.topics.bus import PICK_PLACE_REQUEST, Bus
from rhino.topics.messages import PickPlaceOutcome, PickPlaceRequest
from vision.pick_rule import SeenObject, pick_place_request

PICK_PLACE_RUN = "a pick and place"
WORLD_POINT_OBJECT = 0  # the object id of a pick asked for by its world point (no vision object named)


@dataclass(frozen=True)
class PickProgress:
    """A pick or place run's progress (its thread)."""

    progress: RunProgress


@dataclass(frozen=True)
class PickAnswer:
    """A pick or place request's outcome (refused, started, done, failed, stopped), as on `/rhino/pick_place`."""

    outcome: PickPlaceOutcome


class PickPlaceCommands:
    """Pick and place from a pixel or a world point; a part of `LabSession` (see the module docstring)."""

    # What this part reads of the session (LabSession sets them).
    config: RobotConfig
    robot: RobotLink
    calibration: CalibrationSession
    mode: Mode
    bus: Bus

    def level_at(self, x_cm: float, y_cm: float) -> int:
        """The level of the block at (x, y): the top of the simulator's stack there (a camera
        sees every block top on one plane), else 1 (on the table)."""
        simulator = getattr(self.robot.controller, "simulator", None)
        if simulator is None:
            return 1
        level = level_under(simulator.ground_truth().blocks, x_cm, y_cm, self.config.scene.block_size_cm)
        return level or 1

    def carried_xy_cm(self) -> tuple[float, float] | None:
        """The tool's world x, y while the gripper holds a block, else None."""
        pick_place, snap = self.robot.pick_place, self.robot.latest or self.robot.service.snapshot()
        if pick_place is None or not pick_place.holding or snap is None or snap.pose is None:
            return None
        x_cm, y_cm = snap.pose.position_world_cm[:2]
        return float(x_cm), float(y_cm)

    def pick_request_at_pixel(self, kind: str, row: float, col: float, objects: Sequence[SeenObject],
                              object_id: int | None = None) -> PickPlaceRequest:
        """The request for a pixel by the one rule (vision/pick_rule.py); Refused without a world
        calibration or in a session that may not act, NotABlock for a pick of no block."""
        if not self.mode.may_act or self.robot.pick_place is None:
            raise Refused(self.pick_refusal(kind))
        if not self.calibration.maps_world:
            raise Refused(f"{kind} refused: no calibration maps the camera's pixels to the table")
        block_size_cm = self.robot.pick_place.block_size_cm
        request = pick_place_request(kind, row, col, objects, self.calibration.world_point, block_size_cm,
                                     object_id=object_id, carried_xy_cm=self.carried_xy_cm())
        if request.kind == "pick":
            request = replace(request, level=self.level_at(request.x_cm, request.y_cm))
        return request

    def pick_refusal(self, kind: str) -> str:
        """Why this session does not pick or place (a replay, a station watched)."""
        remote = self.mode.remote
        if remote is not None:
            return f"{kind} refused: {remote.refusal()}"
        return f"{kind} refused: this is a replay, there is no robot to move (nothing sent)"

    def submit_pick_place(self, request: PickPlaceRequest) -> PickPlaceOutcome | None:
        """Publish the request on `/vision/pick_place` (lab 6.4.3: the motion side, subscribed,
        checks and runs it); its first outcome (refused or started), None where nothing runs it."""
        if not self.mode.may_act or self.robot.pick_place is None:
            raise Refused(self.pick_refusal(request.kind))
        self.bus.publish(PICK_PLACE_REQUEST, request)
        return self.robot.pick_place.last_outcome

    def pick_place_world(self, kind: str, x_cm: float, y_cm: float, *, level: int | None = None,
                         occupied_world_cm: Sequence[tuple[float, float]] = ()) -> PickPlaceOutcome | None:
        """Pick the block at world (x, y) cm (its level: the simulator's stack there unless given),
        or place the held block there; the first outcome (the final one: `wait_pick_place`).

        A world point asked for directly has no pixel and names no vision object: pixel (0, 0)
        and object 0 stand for them (the checks want numbers, and a pick an object)."""
        if kind == "pick" and level is None:
            level = self.level_at(x_cm, y_cm)
        request = PickPlaceRequest(kind, float(x_cm), float(y_cm), 0.0, 0.0, WORLD_POINT_OBJECT if kind == "pick"
                                   else None, tuple(occupied_world_cm), level or 1)
        return self.submit_pick_place(request)

    def pick_place_pixel(self, kind: str, row: float, col: float, objects: Sequence[SeenObject],
                         object_id: int | None = None) -> PickPlaceOutcome | None:
        """`pick_request_at_pixel`, submitted."""
        return self.submit_pick_place(self.pick_request_at_pixel(kind, row, col, objects, object_id))

    def wait_pick_place(self, timeout_s: float | None = None) -> PickPlaceOutcome | None:
        """The last request's final outcome (None if it has not ended within `timeout_s`)."""
        pick_place = self.robot.pick_place
        return None if pick_place is None else pick_place.wait(timeout_s)

    def pick_place_control(self, action: str) -> str:
        """pause | resume | stop the pick or place running; why not ("" when done)."""
        pick_place = self.robot.pick_place
        if pick_place is None or not pick_place.running:
            return f"nothing to {action}: no pick or place is running"
        getattr(pick_place, action)()
        return ""

__all__ = ["PICK_PLACE_RUN", "WORLD_POINT_OBJECT", "PickAnswer", "PickPlaceCommands", "PickProgress"]
