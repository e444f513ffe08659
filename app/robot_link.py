"""The robot the app drives: a live controller behind a `RobotService`, or a replay.

A plain object (no textual): the main screen asks it to act and reads its
state; the service's thread reaches the UI only through the listeners the
screen adds (which post messages). `latest` is the newest snapshot the UI
has taken; it is set on the UI thread. The motion side of pick and place
(`PickPlace`, lab 6.4.3) lives here too, on the live service: it subscribes
to the click requests on the bus (never in a replay, whose recorded requests
must not move anything).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from app.keymap import HARD_HOME_KEY
from app.session import SessionBus
from app.settings import AppSettings, open_robot
from rhino.config import RobotConfig
from rhino.controller import Controller
from rhino.errors import RhinoError
from rhino.model.arm import Arm
from rhino.tasks.hanoi import Towers
from rhino.tasks.hanoi_bases import HanoiPositions
from rhino.tasks.hanoi_runner import HanoiRunner, HanoiRunState
from rhino.tasks.pick_place import PickPlace
from rhino.tasks.run import RunProgress
from rhino.tasks.service import ActionEvent, RobotService, RobotSnapshot

if TYPE_CHECKING:
    from app.replay import ReplayService

Listener = Callable[[object], None]
# Notification titles a student can read (the log keeps the error's type).
ERROR_TITLES = {
    "MotorStalled": "Motor stalled",
    "LimitRefused": "Refused: joint limit",
    "DeviceLost": "Controller lost",
    "ProtocolError": "Garbled reply",
    "Timeout": "No answer",
    "EStopActive": "E-stop is on",
    "ReplayOnly": "Replay: no robot",
    "Stopped": "Stopped",
}


def failure_notice(event: ActionEvent) -> tuple[str, str]:
    """The title and text of the notice for a failed action.

    >>> failure_notice(ActionEvent("jog F +10", "failed", "refused while the e-stop is on", "EStopActive"))
    ('E-stop is on', 'jog F +10: refused while the e-stop is on')
    >>> failure_notice(ActionEvent("move", "failed", "E stalled", "MotorStalled"))[1][:45]
    'move: E stalled. The counts may now be off: G'
    """
    kind = event.error_type or "error"
    text = f"{event.name}: {event.error}"
    if kind == "MotorStalled":
        text += f". The counts may now be off: Go Hard Home ({HARD_HOME_KEY}) to recalibrate (lab 1, step 7)."
    return ERROR_TITLES.get(kind, kind), text


class RobotLink:
    """One robot connection: its service, the newest snapshot, the Hanoi run on it."""

    def __init__(
        self, config: RobotConfig, settings: AppSettings, session: SessionBus,
        controller: Controller | None = None, replay_path: Path | None = None,
    ) -> None:
        self.config = config
        self.arm = Arm(config)
        self.settings = settings  # as connected (the palette's connect changes them)
        self.session = session
        self.controller = controller
        self.replay: ReplayService | None = None
        self.service: RobotService | ReplayService = self._open_service(controller, replay_path)
        self.latest: RobotSnapshot | None = None
        self.hanoi: HanoiRunner | None = None
        self.pick_place: PickPlace | None = None
        # What `open_pick_place` was given, so a new connection gets its own PickPlace.
        self._pick_place_hooks: tuple | None = None
        self._listeners: list[Listener] = []

    def _open_service(self, controller: Controller | None, replay_path: Path | None) -> RobotService | ReplayService:
        """A recording replayed in the robot's place (RecordingError on a bad file), or the controller."""
        if replay_path is not None:
            from app.replay import ReplayService

            # No session listener: the snapshots come from the bus already.
            self.replay = ReplayService(replay_path, self.config, self.session.bus)
            return self.replay
        service = RobotService(controller, self.config, poll_s=self.settings.poll_s)
        service.add_listener(self.session.robot_event)
        line = getattr(controller, "line", None)
        if line is not None:
            line.on_exchange = self.session.command
        return service

    @property
    def label(self) -> str:
        """What the header says: the replay's position, or the robot."""
        return self.replay.position_text() if self.replay is not None else self.settings.robot_label

    def add_listener(self, listener: Listener) -> None:
        """Called on the service's thread with every changed snapshot and every action event;
        kept across `connect`."""
        self._listeners.append(listener)
        self.service.add_listener(listener)

    def start(self) -> None:
        self.service.start()

    def close(self) -> None:
        if self.hanoi is not None and not self.hanoi.state.finished:
            self.hanoi.stop()
        if self.pick_place is not None:
            self.pick_place.stop()
            self.pick_place.close()
            self.pick_place = None
        self.service.close()

    def connect(self, url: str, protocol: str) -> None:
        """Close this connection and open `url` in its place (RhinoError, and nothing
        changed, when the new port cannot be opened)."""
        settings = replace(self.settings, port_url=url or None, protocol=protocol)
        controller = open_robot(self.config, settings)
        self.close()
        self.settings, self.controller, self.latest, self.hanoi = settings, controller, None, None
        self.replay = None  # a replay is left for the live robot
        self.service = self._open_service(controller, None)
        for listener in self._listeners:
            self.service.add_listener(listener)
        if self._pick_place_hooks is not None:
            self.open_pick_place(*self._pick_place_hooks)
        self.start()

    # ------------------------------------------------------------ reading
    def current_counts(self) -> dict[str, int] | None:
        snap = self.latest or self.service.snapshot()
        return dict(snap.status.counts) if snap else None

    @property
    def moving(self) -> bool:
        snap = self.latest
        return snap is not None and bool(snap.busy or snap.status.moving)

    # ------------------------------------------------------------ acting
    def cartesian_jog(self, axis: str, amount: float) -> str:
        """Move the tool `amount` cm along world `axis` (x, y, z), or pitch it `amount` deg.
        Returns why nothing was sent, or "" when the move was sent."""
        snap = self.latest
        if snap is None or snap.pose is None:
            return "no pose yet"
        x, y, z = snap.pose.position_world_cm
        pitch, roll = snap.pose.pitch_deg, snap.pose.roll_deg
        if axis == "x":
            x += amount
        elif axis == "y":
            y += amount
        elif axis == "z":
            z += amount
        else:
            pitch += amount
        try:
            result = self.arm.ik(x, y, z, pitch, roll)
        except RhinoError as exc:
            return f"cartesian {axis} {amount:+g}: not sent: {exc}"
        self.service.move_to_angles(result.solution.angles_deg)
        return ""

    def move_to_angles(self, angles_deg: Sequence[float]) -> None:
        self.service.move_to_angles(angles_deg)

    # ------------------------------------------------------------ pick and place (lab 6.4.3)
    def open_pick_place(
        self, block_top_cm: float | None, busy: Callable[[], str | None],
        on_progress: Callable[[RunProgress], None],
    ) -> PickPlace | None:
        """The motion side on this connection, subscribed to the bus's click requests (None in a
        replay). `busy()` names another run on the arm; `on_progress` is called on the run's thread."""
        self._pick_place_hooks = (block_top_cm, busy, on_progress)
        if self.pick_place is not None:
            self.pick_place.close()
        self.pick_place = None
        if self.replay is None:
            self.pick_place = PickPlace(self.service, self.config, self.session.bus, block_top_cm,
                                        busy=busy, on_progress=on_progress)
        return self.pick_place

    def set_block_top(self, block_top_cm: float | None) -> None:
        """The block-top height of a new calibration (the heights the arm grips and sets down at)."""
        if self._pick_place_hooks is not None:
            self._pick_place_hooks = (block_top_cm, *self._pick_place_hooks[1:])
        if self.pick_place is not None:
            self.pick_place.block_top_cm = block_top_cm

    @property
    def pick_place_running(self) -> bool:
        return self.pick_place is not None and self.pick_place.running

    # ------------------------------------------------------------ Hanoi (lab 2)
    @property
    def hanoi_running(self) -> bool:
        return self.hanoi is not None and not self.hanoi.state.finished

    def start_hanoi(
        self, positions: HanoiPositions, blocks: int, start: int, dest: int,
        on_state: Callable[[HanoiRunState], None], towers: Towers | None = None,
    ) -> HanoiRunner:
        """A new run (not yet started: the caller shows its plan, then starts it).
        `on_state` is called on the runner's thread, or on the caller's for pause;
        with `towers` it starts from the blocks as they stand."""
        self.hanoi = HanoiRunner(self.service, positions, blocks, start, dest, on_state, towers=towers)
        return self.hanoi

    def reset_scene(self, start_base: int, block_count: int) -> str:
        """Restack the simulator's tower (`block_count` blocks at `start_base`); returns
        why not (nothing changed), or "" when done. Refused on a real robot and in a replay."""
        if self.replay is not None:
            return "reset scene: a replay shows the recorded scene; nothing can be reset"
        simulator = getattr(self.controller, "simulator", None)
        if simulator is None:
            return ("reset scene works on the simulator only: on the real robot, stack the blocks "
                    f"by hand ({block_count} at base {start_base}, 1 on top)")
        if self.hanoi_running:
            return "reset scene: a Hanoi run is on: stop it first; nothing changed"
        if self.moving:
            return "reset scene: the arm is moving: wait for it to stop; nothing changed"
        problem = simulator.reset_scene(start_base, block_count)
        return f"reset scene: {problem}; nothing changed" if problem else ""

    def hanoi_control(self, action: str) -> str:
        """pause | resume | stop the run; returns why not, or "" when done."""
        runner = self.hanoi
        state = runner.state.state if runner is not None else None
        if action == "pause":
            if runner is None or state != "running":
                return "nothing to pause: no run is on"
            runner.pause()
        elif action == "resume":
            if runner is None or state != "paused":
                return "nothing to resume: no run is paused"
            runner.resume()
        elif action == "stop":
            if runner is None or runner.state.finished:
                return "nothing to stop: no run is on"
            runner.stop()
        return ""
