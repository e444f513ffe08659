"""The robot the app drives: a live controller behind a `RobotService`, a replay, or a station watched.

A plain object (no textual): the main screen asks it to act and reads its
state; the service's thread reaches the UI only through the listeners the
screen adds (which post messages). `latest` is the newest snapshot the UI
has taken; it is set on the UI thread. The motion side of pick and place
(`PickPlace`, lab 6.4.3) lives here too, on the live service: it subscribes
to the click requests on the bus (never in a replay, whose recorded requests
must not move anything).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from app.session import SessionBus
from app.settings import AppSettings, open_robot
from rhino.config import RobotConfig
from rhino.controller import Controller
from rhino.controller.base import limit_problems
from rhino.controller.slips import HARD_HOME_HINT
from rhino.errors import RhinoError
from rhino.model.arm import Arm
from rhino.model.encoders import JOINT_MOTORS, counts_to_angles, limit_breaches
from rhino.tasks.hanoi import Towers
from rhino.tasks.hanoi_bases import HanoiPositions
from rhino.tasks.hanoi_runner import HanoiRunner, HanoiRunState
from rhino.tasks.pick_place import PickPlace
from rhino.tasks.run import RunProgress
from rhino.tasks.service import ActionEvent, RobotService, RobotSnapshot

if TYPE_CHECKING:
    from app.bus_robot import BusRobot
    from app.remote import RemoteService, RemoteStation
    from app.replay import ReplayService

Listener = Callable[[object], None]
# Notification titles a student can read (the log keeps the error's type).
ERROR_TITLES = {
    "MotorStalled": "Motor slipped",
    "LimitRefused": "Refused: joint limit",
    "DeviceLost": "Controller lost",
    "ProtocolError": "Garbled reply",
    "Timeout": "No answer",
    "EStopActive": "E-stop is on",
    "ReplayOnly": "Replay: no robot",
    "WatchedOnly": "Read-only: watched",
    "Stopped": "Stopped",
}


def failure_notice(event: ActionEvent) -> tuple[str, str]:
    """The title and text of the notice for a failed action.

    >>> failure_notice(ActionEvent("jog F +10", "failed", "refused while the e-stop is on", "EStopActive"))
    ('E-stop is on', 'jog F +10: refused while the e-stop is on')
    >>> failure_notice(ActionEvent("move", "failed", "motor E stalled (code 104)", "MotorStalled"))[1]
    'move: motor E stalled (code 104): the counts no longer match the arm; hard home (H) to re-zero'
    """
    kind = event.error_type or "error"
    text = f"{event.name}: {event.error}"
    if kind == "MotorStalled" and HARD_HOME_HINT not in text:
        text += f": {HARD_HOME_HINT}"  # a stall the driver did not word as a slip (a failed hard home)
    return ERROR_TITLES.get(kind, kind), text


def jog_within_limits(config: RobotConfig, current: Mapping[str, int], motor: str, counts: int) -> tuple[int, str]:
    """The part of a jog that stays inside the joint limits, and what stopped it ("" if nothing).

    A jog that would cross a limit goes to the limit instead of being refused whole (a held key
    near a limit). From outside the limits the jog is left as asked: the controller allows a
    move back in.

    >>> from rhino.config import load_default_config
    >>> cfg = load_default_config()
    >>> near = dict.fromkeys("ABCDEF", 0) | {"F": 650}  # theta1 = 148 deg
    >>> jog_within_limits(cfg, near, "F", 10)
    (10, '')
    >>> allowed, note = jog_within_limits(cfg, near, "F", 360); allowed, note
    (54, 'jog F +360: stopped at theta1 limit 160 deg')
    >>> jog_within_limits(cfg, near | {"F": near["F"] + allowed}, "F", 10)
    (0, 'jog F +10: at theta1 limit 160 deg, nothing sent')
    """
    if not limit_problems(config, current, {motor: current[motor] + counts}):
        return counts, ""
    if limit_problems(config, current, {motor: current[motor]}):
        return counts, ""  # already outside: the controller decides (a move back in is allowed)
    sign, inside, outside = (1 if counts > 0 else -1), 0, abs(counts)
    while outside - inside > 1:  # the counts inside the limits are an interval: bisect its end
        mid = (inside + outside) // 2
        if limit_problems(config, current, {motor: current[motor] + sign * mid}):
            outside = mid
        else:
            inside = mid
    allowed = sign * inside
    where = f"the end of motor {motor}'s travel"
    if motor in JOINT_MOTORS and config.limits_deg is not None:
        target = {m: current[m] for m in JOINT_MOTORS} | {motor: current[motor] + counts}
        breaches = limit_breaches(config.limits_deg, counts_to_angles(config, target))
        if breaches:
            b = breaches[0]
            where = f"theta{b.joint} limit {b.high_deg if b.angle_deg > b.high_deg else b.low_deg:g} deg"
    if allowed == 0:
        return 0, f"jog {motor} {counts:+d}: at {where}, nothing sent"
    return allowed, f"jog {motor} {counts:+d}: stopped at {where}"


class RobotLink:
    """One robot connection: its service, the newest snapshot, the Hanoi run on it."""

    def __init__(
        self, config: RobotConfig, settings: AppSettings, session: SessionBus,
        controller: Controller | None = None, replay_path: Path | None = None,
        remote: RemoteStation | None = None,
    ) -> None:
        self.config = config
        self.arm = Arm(config)
        self.settings = settings  # as connected (the palette's connect changes them)
        self.session = session
        self.controller = controller
        self.replay: ReplayService | None = None
        self.remote: RemoteService | None = None  # a station watched from the classroom (app/remote.py)
        self.service: RobotService | BusRobot = self._open_service(controller, replay_path, remote)
        self.latest: RobotSnapshot | None = None
        self.hanoi: HanoiRunner | None = None
        self.pick_place: PickPlace | None = None
        # What `open_pick_place` was given, so a new connection gets its own PickPlace.
        self._pick_place_hooks: tuple | None = None
        self._listeners: list[Listener] = []
        # Jogs: one sent at a time, at most one waiting (the newest press replaces it).
        self._jog_lock = threading.RLock()  # a refused jog's callback runs at once, inside submit
        self._jog_sent: Future | None = None
        self._jog_sent_target: tuple[str, int] | None = None
        self._jog_waiting: tuple[str, int] | None = None

    def _open_service(self, controller: Controller | None, replay_path: Path | None,
                      remote: RemoteStation | None = None) -> RobotService | BusRobot:
        """A recording replayed in the robot's place (RecordingError on a bad file), a station
        watched from the classroom, or the controller."""
        if remote is not None:
            from app.remote import RemoteService

            self.remote = RemoteService(remote, self.config, self.session.bus)
            return self.remote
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
        """What the header says: the replay's position, the station watched, or the robot."""
        watched = self.watched
        return watched.position_text() if watched is not None else self.settings.robot_label

    @property
    def watched(self) -> ReplayService | RemoteService | None:
        """The read-only view's service (a replay, or a station watched), None when live:
        nothing is sent, nothing recorded, the panes follow the bus."""
        return self.replay if self.replay is not None else self.remote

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
        if self.remote is not None:
            raise RhinoError(f"this is {self.remote.name}, watched from the classroom: nothing is connected "
                             "here (quit with ctrl+q to go back to the classroom)")
        settings = replace(self.settings, port_url=url or None, protocol=protocol)
        controller = open_robot(self.config, settings)
        self.close()
        self.settings, self.controller, self.latest, self.hanoi = settings, controller, None, None
        with self._jog_lock:
            self._jog_sent = self._jog_sent_target = self._jog_waiting = None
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

    @property
    def jogging(self) -> bool:
        """A jog is running or waiting to run (a press now would replace the waiting one)."""
        with self._jog_lock:
            return self._jog_sent is not None or self._jog_waiting is not None

    # ------------------------------------------------------------ acting
    def jog(self, motor: str, counts: int) -> str:
        """Jog `motor` by `counts`, up to the joint limit; returns what stopped it ("" if nothing).

        One jog is sent at a time; a press while it runs waits, replacing any press already
        waiting (a held key does not pile up moves that go on after it is let go)."""
        if self.watched is not None:
            self.service.jog(motor, counts)  # refused, as every action in a replay or a station watched
            return ""
        with self._jog_lock:
            current = dict(self.service.snapshot().status.counts)
            if self._jog_sent is not None:
                sent_motor, sent_target = self._jog_sent_target or (motor, current[motor])
                current[sent_motor] = sent_target  # where the jog running will leave it
                allowed, note = jog_within_limits(self.config, current, motor, counts)
                self._jog_waiting = (motor, allowed) if allowed else None
                return note
            allowed, note = jog_within_limits(self.config, current, motor, counts)
            if allowed:
                self._send_jog(motor, allowed, current[motor])
            return note

    def _send_jog(self, motor: str, counts: int, now: int) -> None:
        future = self.service.jog(motor, counts)
        self._jog_sent, self._jog_sent_target = future, (motor, now + counts)
        future.add_done_callback(self._jog_done)

    def _jog_done(self, future: Future) -> None:
        """On the service's thread: the jog ended; send the one waiting (none after a failure)."""
        with self._jog_lock:
            if future is not self._jog_sent:
                return
            self._jog_sent = self._jog_sent_target = None
            waiting, self._jog_waiting = self._jog_waiting, None
            if waiting is None or future.exception() is not None:
                return
            motor, counts = waiting
            current = self.service.snapshot().status.counts
            allowed, _ = jog_within_limits(self.config, current, motor, counts)
            if allowed:
                self._send_jog(motor, allowed, current[motor])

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
        replay or a station watched). `busy()` names another run on the arm; `on_progress` is called on the run's thread."""
        self._pick_place_hooks = (block_top_cm, busy, on_progress)
        if self.pick_place is not None:
            self.pick_place.close()
        self.pick_place = None
        if self.watched is None:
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
        """Restack the simulator's tower (`block_count` blocks at `start_base`) and open the
        gripper; returns why not (nothing changed), or "" when done. Refused on a real robot
        and in a replay."""
        if self.replay is not None:
            return "reset scene: a replay shows the recorded scene; nothing can be reset"
        if self.remote is not None:
            return f"reset scene: {self.remote.name} is watched read-only from the classroom; nothing was reset"
        simulator = getattr(self.controller, "simulator", None)
        if simulator is None:
            return ("reset scene works on the simulator only: on the real robot, stack the blocks "
                    f"by hand ({block_count} at base {start_base}, 1 on top)")
        if self.hanoi_running:
            return "reset scene: a Hanoi run is on: stop it first; nothing changed"
        if self.moving:
            return "reset scene: the arm is moving: wait for it to stop; nothing changed"
        problem = simulator.reset_scene(start_base, block_count)
        if problem:
            return f"reset scene: {problem}; nothing changed"
        self.service.ungrip()  # the fingers open, as at start-up (a stopped run may have left them shut)
        return ""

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
