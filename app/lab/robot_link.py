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
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, cast

from app.lab.jog_presses import (
    JOG_BACKLOG_S,
    backlog_room,
    jog_within_limits,
    merge_press,
    move_time_s,
    offset_pose,
)
from app.lab.session_bus import SessionBus
from app.lab.settings import AppSettings, open_robot
from rhino.config import RobotConfig
from rhino.controller import Controller
from rhino.controller.slips import HARD_HOME_HINT
from rhino.errors import RhinoError
from rhino.model.arm import Arm
from rhino.model.encoders import angles_to_counts
from rhino.tasks.hanoi import Towers
from rhino.tasks.hanoi_bases import HanoiPositions
from rhino.tasks.hanoi_runner import HanoiRunner, HanoiRunState
from rhino.tasks.pick_place import PickPlace, PlaceVerifier
from rhino.tasks.run import RunProgress
from rhino.tasks.service import ActionEvent, RobotService, RobotSnapshot

if TYPE_CHECKING:
    from app.lab.bus_robot import BusRobot
    from app.lab.remote import RemoteService, RemoteStation
    from app.lab.replay import ReplayService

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
        self.remote: RemoteService | None = None  # a station watched from the classroom (app/lab/remote.py)
        self.service: RobotService | BusRobot = self._open_service(controller, replay_path, remote)
        self.latest: RobotSnapshot | None = None
        self.hanoi: HanoiRunner | None = None
        self.pick_place: PickPlace | None = None
        # What `open_pick_place` was given, so a new connection gets its own PickPlace.
        self._pick_place_hooks: tuple | None = None
        self._listeners: list[Listener] = []
        # Jogs: one sent at a time; the presses meanwhile wait, summed (`merge_press`), up to
        # JOG_BACKLOG_S of motion still to do (`backlog_room`).
        self._jog_lock = threading.RLock()  # a refused jog's callback runs at once, inside submit
        self._jog_sent: Future | None = None
        self._jog_sent_target: tuple[str, int, int] | None = None  # motor, target, counts sent
        self._jog_waiting: list[tuple[str, int]] = []
        self.jog_error: BaseException | None = None  # why the last press or hold's jogs ended short
        self.jog_trimmed_counts = 0  # presses beyond the backlog (a held key outrunning the arm)
        self.cartesian_trimmed_presses = 0  # the same, of Cartesian jogs
        self._jog_trim_note = ""  # what `take_jog_trim_note` says next; said once a hold
        self._jog_trim_said = False
        # Cartesian jogs, the same way: the move running (its pose and angles), the one waiting.
        self._cart_sent: Future | None = None
        self._cart_sent_pose: tuple[tuple[float, ...], tuple[float, ...]] = ((), ())
        self._cart_waiting: tuple[tuple[float, ...], tuple[float, ...]] | None = None

    def _open_service(self, controller: Controller | None, replay_path: Path | None,
                      remote: RemoteStation | None = None) -> RobotService | BusRobot:
        """A recording replayed in the robot's place (RecordingError on a bad file), a station
        watched from the classroom, or the controller."""
        if remote is not None:
            from app.lab.remote import RemoteService

            self.remote = RemoteService(remote, self.config, self.session.bus)
            return self.remote
        if replay_path is not None:
            from app.lab.replay import ReplayService

            # No session listener: the snapshots come from the bus already.
            self.replay = ReplayService(replay_path, self.config, self.session.bus)
            return self.replay
        if controller is None:
            raise RhinoError("no controller to drive: give a port, the simulator, a replay or a station")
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
            self._jog_sent = self._jog_sent_target = self._cart_sent = self._cart_waiting = None
            self._jog_waiting = []
        self.replay = None  # a replay is left for the live robot
        self.service = self._open_service(controller, None)
        for listener in self._listeners:
            self.service.add_listener(listener)
        if self._pick_place_hooks is not None:
            self.open_pick_place(*self._pick_place_hooks)
        self.start()

    # ------------------------------------------------------------ reading
    def _counts_now(self) -> dict[str, int]:
        """The service's counts now (live: it has a snapshot from its first poll on)."""
        snap = self.service.snapshot()
        if snap is None:
            raise RhinoError("no counts from the controller yet")
        return dict(snap.status.counts)

    def current_counts(self) -> dict[str, int] | None:
        snap = self.latest or self.service.snapshot()
        return dict(snap.status.counts) if snap else None

    @property
    def moving(self) -> bool:
        snap = self.latest
        return snap is not None and bool(snap.busy or snap.status.moving)

    @property
    def jogging(self) -> bool:
        """A jog is running or presses wait to run (a press now is added to them)."""
        with self._jog_lock:
            return self._jog_sent is not None or bool(self._jog_waiting) or self._cart_sent is not None

    # ------------------------------------------------------------ acting
    def jog(self, motor: str, counts: int) -> str:
        """Jog `motor` by `counts`, up to the joint limit; returns what stopped it ("" if nothing).

        One jog is sent at a time; presses while it runs wait and are summed, so a burst moves
        by the sum of its presses. The motion still to do is kept to JOG_BACKLOG_S of the arm's
        time: a held key, repeating faster than the arm moves, keeps it moving and does not
        pile up motion that goes on long after it is let go (`jog_trimmed_counts` counts what
        was left out)."""
        if self.watched is not None:
            self.service.jog(motor, counts)  # refused, as every action in a replay or a station watched
            return ""
        with self._jog_lock:
            current = self._counts_now()
            if self._jog_sent is None and not self._jog_waiting:
                self._jog_trim_said = False  # a new press or hold
                self.jog_error = None
                allowed, note = jog_within_limits(self.config, current, motor, counts)
                if allowed:
                    self._send_jog(motor, allowed, current[motor])
                return note
            outstanding: dict[str, int] = {}
            if self._jog_sent_target is not None:
                sent_motor, sent_target, sent_counts = self._jog_sent_target
                # Its rest; at most its size (queued behind another action, the arm is elsewhere).
                outstanding[sent_motor] = min(abs(sent_target - current[sent_motor]), abs(sent_counts))
                current[sent_motor] = sent_target  # where the jog running will leave it
            for m, n in self._jog_waiting:
                outstanding[m] = outstanding.get(m, 0) + abs(n)
                current[m] += n  # where the presses waiting will leave it
            allowed, note = jog_within_limits(self.config, current, motor, counts)
            last = self._jog_waiting[-1] if self._jog_waiting else None
            undo = 0  # a press back against the presses waiting always counts: it shortens them
            if last is not None and last[0] == motor and last[1] * allowed < 0:
                undo = allowed if abs(allowed) <= abs(last[1]) else -last[1]
                outstanding[motor] -= abs(undo)
            room = undo + backlog_room(self.config, outstanding, motor, allowed - undo)
            self.jog_trimmed_counts += abs(allowed - room)
            if room != allowed:
                self._say_trimmed(f"jog {motor}")
            if room:
                self._jog_waiting = merge_press(self._jog_waiting, motor, room)
            return note if room == allowed else ""  # cut short of the limit: not at it yet

    def wait_jogs(self, timeout_s: float | None = None) -> bool:
        """Wait for the jogs (motor and Cartesian) sent and waiting to end, each the next's; False
        when they have not within `timeout_s` (a failed one ends the wait: none waits after it)."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            with self._jog_lock:
                future = self._jog_sent or self._cart_sent
            if future is None:
                return True
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            try:
                future.exception(timeout=left)
            except TimeoutError:
                return False
            while True:  # a future wakes its waiters before its done callback sends the next press
                with self._jog_lock:
                    if future is not self._jog_sent and future is not self._cart_sent:
                        break
                time.sleep(0)  # the callback's thread runs it now

    def _say_trimmed(self, what: str) -> None:
        if not self._jog_trim_said:
            self._jog_trim_said = True
            self._jog_trim_note = (f"{what}: the key repeats faster than the arm moves: presses beyond "
                                   f"{JOG_BACKLOG_S:g} s of motion are left out, so the arm stops soon "
                                   "after the key is let go")

    def take_jog_trim_note(self) -> str:
        """Once a hold: a held key outran the arm and presses were left out ("" otherwise)."""
        with self._jog_lock:
            note, self._jog_trim_note = self._jog_trim_note, ""
            return note

    def _send_jog(self, motor: str, counts: int, now: int) -> None:
        future = self.service.jog(motor, counts)
        self._jog_sent, self._jog_sent_target = future, (motor, now + counts, counts)
        future.add_done_callback(self._jog_done)

    def _jog_done(self, future: Future) -> None:
        """On the service's thread: the jog ended; send the presses waiting, in order, each cut
        again at the limit from where the arm is (none after a failure: a stall, the e-stop)."""
        with self._jog_lock:
            if future is not self._jog_sent:
                return
            self._jog_sent = self._jog_sent_target = None
            if future.exception() is not None:
                self.jog_error = future.exception()
                self._jog_waiting = []
                return
            while self._jog_waiting:
                motor, counts = self._jog_waiting.pop(0)
                current = self._counts_now()
                allowed, _ = jog_within_limits(self.config, current, motor, counts)
                if allowed:
                    self._send_jog(motor, allowed, current[motor])
                    return

    def cartesian_jog(self, axis: str, amount: float) -> str:
        """Move the tool `amount` cm along world `axis` (x, y, z), or pitch it `amount` deg.
        Returns why nothing was sent, or "" when the move was sent (or added to the one waiting).

        As the motor jogs: one move is sent at a time; presses meanwhile add to the pose the
        next one goes to (5 presses of pagedown: 5 cm down), up to JOG_BACKLOG_S of motion
        from the pose the move running goes to."""
        with self._jog_lock:
            if self._cart_sent is not None:
                base = (self._cart_waiting or self._cart_sent_pose)[0]
            else:
                snap = self.latest
                if snap is None or snap.pose is None:
                    return "no pose yet"
                base = (*snap.pose.position_world_cm, snap.pose.pitch_deg, snap.pose.roll_deg)
            pose = offset_pose(base, axis, amount)
            try:
                angles = self.arm.ik(*pose).solution.angles_deg
            except RhinoError as exc:
                return f"cartesian {axis} {amount:+g}: not sent: {exc}"
            if self.watched is not None:
                self.service.move_to_angles(angles)  # refused, as every action in a replay or a station watched
                return ""
            if self._cart_sent is None:
                self._jog_trim_said = False  # a new press or hold
                self._send_cartesian(pose, angles)
                return ""
            running = angles_to_counts(self.config, self._cart_sent_pose[1])
            if move_time_s(self.config, running, angles_to_counts(self.config, angles)) > JOG_BACKLOG_S:
                self.cartesian_trimmed_presses += 1
                self._say_trimmed(f"cartesian {axis}")
                return ""
            self._cart_waiting = (pose, tuple(angles))
            return ""

    def _send_cartesian(self, pose: tuple[float, ...], angles: Sequence[float]) -> None:
        future = self.service.move_to_angles(angles)
        self._cart_sent, self._cart_sent_pose = future, (pose, tuple(angles))
        future.add_done_callback(self._cartesian_done)

    def _cartesian_done(self, future: Future) -> None:
        """On the service's thread: the move ended; send the one the presses waiting add up to
        (none after a failure: a stall, the e-stop)."""
        with self._jog_lock:
            if future is not self._cart_sent:
                return
            self._cart_sent = None
            waiting, self._cart_waiting = self._cart_waiting, None
            if waiting is not None and future.exception() is None:
                self._send_cartesian(*waiting)

    def move_to_angles(self, angles_deg: Sequence[float]) -> None:
        self.service.move_to_angles(angles_deg)

    # ------------------------------------------------------------ pick and place (lab 6.4.3)
    def open_pick_place(
        self, block_top_cm: float | None, busy: Callable[[], str | None],
        on_progress: Callable[[RunProgress], None], place_verifier: PlaceVerifier | None = None,
    ) -> PickPlace | None:
        """The motion side on this connection, subscribed to the bus's click requests (None in a
        replay or a station watched). `busy()` names another run on the arm; `on_progress` is called on the run's thread;
        `place_verifier` is the camera's check of a place (where there is no simulator)."""
        self._pick_place_hooks = (block_top_cm, busy, on_progress, place_verifier)
        if self.pick_place is not None:
            self.pick_place.close()
        self.pick_place = None
        if self.watched is None:
            self.pick_place = PickPlace(self.service, self.config, self.session.bus, block_top_cm,
                                        busy=busy, on_progress=on_progress, place_verifier=place_verifier)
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
        # A read-only view's runner fails on its first refused action (the notice says why).
        service = cast(RobotService, self.service)
        self.hanoi = HanoiRunner(service, positions, blocks, start, dest, on_state, towers=towers)
        return self.hanoi

    def reset_scene(self, start_base: int, block_count: int) -> str:
        """Restack the simulator's tower (`block_count` blocks at `start_base`) and open the
        gripper; returns why not (nothing changed), or "" when done. Refused on a real robot
        and in a replay."""
        return self._reset_world(
            "reset scene", start_base, block_count, None,
            f"on the real robot, stack the blocks by hand ({block_count} at base {start_base}, 1 on top)")

    def set_out_lab6(self) -> str:
        """The simulator's blocks set out for lab 6's steps (`rhino.sim.lab6`: two single blocks
        on a line parallel to the world y axis, the tower restacked as the scene has it) and the
        gripper opened; returns why not (nothing changed), or "" when done."""
        from rhino.sim.lab6 import lab6_single_blocks

        scene = self.config.scene
        singles = lab6_single_blocks(scene)
        if isinstance(singles, str):
            return f"set out the blocks: {singles}; nothing changed"
        return self._reset_world(
            "set out the blocks", scene.tower_start_base, scene.tower_block_count, singles,
            "on the real robot, set two blocks on a line parallel to the world y axis (the same x_w, "
            "as measured from the base), with the arm or by hand, then take a new frame (u)")

    def _reset_world(self, what: str, start_base: int, block_count: int, singles, by_hand: str) -> str:
        """The simulator's world rebuilt (the Hanoi pane's reset and the wizard's set-out share it)."""
        if self.replay is not None:
            return f"{what}: a replay shows the recorded scene; nothing can be changed"
        if self.remote is not None:
            return f"{what}: {self.remote.name} is watched read-only from the classroom; nothing was changed"
        simulator = getattr(self.controller, "simulator", None)
        if simulator is None:
            return f"{what} works on the simulator only: {by_hand}"
        if self.hanoi_running:
            return f"{what}: a Hanoi run is on: stop it first; nothing changed"
        if self.pick_place_running:
            return f"{what}: a pick and place is running: stop it first; nothing changed"
        if self.moving:
            return f"{what}: the arm is moving: wait for it to stop; nothing changed"
        problem = simulator.reset_scene(start_base, block_count, singles)
        if problem:
            return f"{what}: {problem}; nothing changed"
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
