"""One lab session: the robot, the programs, the calibration, the bus and its recording, the log.

`LabSession` is what the app, a headless command or a student's own program
holds (textual-free). It is made once from a robot config and the settings,
with a controller (live), a recording (replay) or a station of the lab room
(watched); its `mode` (app/lab/modes.py) says which, once. It owns

- the `SessionBus` (`session_bus`, its `bus`) and the recording of it,
- the `ActivityLog` (`activity`), the `RobotLink` (`robot`), the `ProgramSession`
  (`programs`), the `CalibrationSession` (`calibration`),
- the camera's lifetime (`camera`, app/lab/session_camera.py),
- the one-run-at-a-time arbiter (`run_on_arm`, `arm_busy`),

and offers typed commands: `jog`, `cartesian_jog`, `hard_home`, `soft_home`,
`grip`, `ungrip`, `move_to_counts`, `store_step`, `program_control` (`play`, `pause`, `stop`),
`run_hanoi`, `pick_place_world`, `pick_place_pixel` (app/lab/session_pick.py), `stop_runs`,
`estop`, `clear_estop`, `close` (app/lab/headless.py's `open_session` opens one for a
command or a script, and cleans up). A pendant action is recorded (`/rhino/pendant`)
inside its command, so a key, the palette and a script are recorded alike.

Events go out to the listeners (`listen`), on the thread they happen on: the
robot's `RobotSnapshot`s and `ActionEvent`s, and `ProgramChanged`,
`ProgramNote`, `HanoiChanged`, `PickProgress`, `PickAnswer` (below). The app
turns them into Textual messages; a script waits on them.

>>> from rhino.config import load_default_config
>>> from app.lab.settings import AppSettings
>>> lab = LabSession(load_default_config(), AppSettings(sim_clock="fast", record=False))
>>> lab.mode.kind, lab.mode.may_act, lab.arm_busy("a program")
('live', True, None)
>>> lab.close()
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, cast

from app.keymap import ESTOP_KEY
from app.lab.activity_log import ActivityLog, strip_tags
from app.lab.calibration_session import CalibrationSession
from app.lab.modes import EstopOutcome, LiveMode, Mode, Notices, Refused, ReplayMode, WatchedMode
from app.lab.program_session import ProgramSession
from app.lab.robot_link import RobotLink
from app.lab.session_bus import SessionBus
from app.lab.session_camera import SessionCamera
from app.lab.session_pick import PICK_PLACE_RUN, PickAnswer, PickPlaceCommands, PickProgress
from app.lab.settings import AppSettings
from recordings.markers import ESTOP_COMMAND
from rhino.config import RobotConfig
from rhino.controller import Controller
from rhino.tasks.hanoi import Towers
from rhino.tasks.hanoi_bases import HanoiPositions
from rhino.tasks.hanoi_runner import PROGRAM_NAME as HANOI_NAME
from rhino.tasks.hanoi_runner import HanoiRunner, HanoiRunState
from rhino.tasks.player import PlayerState
from rhino.tasks.service import RobotService
from rhino.tasks.target_point import start_move_to_point
from rhino.topics.bus import PICK_PLACE_OUTCOME, Envelope
from rhino.topics.messages import RunListing

if TYPE_CHECKING:
    from app.lab.remote import RemoteStation

Listener = Callable[[object], None]
PROGRAM_RUN = "a program"
HANOI_RUN = "the Tower of Hanoi"


# ------------------------------------------------------------ events out
@dataclass(frozen=True)
class ProgramChanged:
    """The program player's state (its thread, or the caller's for pause); recorded already."""

    state: PlayerState


@dataclass(frozen=True)
class ProgramNote:
    """A grip step closed on nothing and the play goes on (the student chose so)."""

    text: str


@dataclass(frozen=True)
class HanoiChanged:
    """A Hanoi run's state (the runner's thread); recorded already."""

    state: HanoiRunState


@dataclass(frozen=True)
class Outcome:
    """What a command did or why it did nothing, in words: `ok`; `text` for a notice (""
    none) with its `severity`; `logged`: the Log keeps it too."""

    ok: bool = True
    text: str = ""
    severity: str = "information"
    logged: bool = False


def mode_for(robot: RobotLink) -> Mode:
    """The mode of the robot link as opened (a replay, a station watched, or live)."""
    if robot.replay is not None:
        return ReplayMode(robot.replay)
    if robot.remote is not None:
        return WatchedMode(robot.remote)
    return LiveMode(lambda: robot.service)


class LabSession(PickPlaceCommands):
    """See the module docstring."""

    def __init__(
        self, config: RobotConfig, settings: AppSettings, controller: Controller | None = None,
        replay_path: Path | None = None, remote: RemoteStation | None = None,
        plain: Callable[[str], str] = strip_tags,
    ) -> None:
        if controller is None and replay_path is None and remote is None:
            from app.lab.settings import open_robot

            controller = open_robot(config, settings)
        self.config = config
        self.session_bus = SessionBus(config, settings.protocol)
        self.bus = self.session_bus.bus
        self.activity = ActivityLog(self.session_bus, plain=plain)
        # RecordingError (a bad replay file) or RhinoError here.
        self.robot = RobotLink(config, settings, self.session_bus, controller, replay_path, remote)
        self.programs = ProgramSession()
        self.calibration = CalibrationSession(settings.calibration_path, self.bus)
        self.mode: Mode = mode_for(self.robot)
        self.camera = SessionCamera(self)
        self._listeners: list[Listener] = []
        self.robot.add_listener(self._emit)
        self._outcomes = self.bus.subscribe(PICK_PLACE_OUTCOME, self._pick_outcome)
        self._closed = False

    @property
    def settings(self) -> AppSettings:
        return self.robot.settings  # as connected (a connect changes them)

    @property
    def label(self) -> str:
        """What the header says: the robot, the replay's position, or the station watched."""
        return self.mode.label(self.settings.robot_label)

    # ------------------------------------------------------------ events
    def listen(self, listener: Listener) -> None:
        """`listener(event)` on the thread the event happens on (see the module docstring)."""
        self._listeners.append(listener)

    def _emit(self, event: object) -> None:
        for listener in list(self._listeners):
            listener(event)

    def _pick_outcome(self, envelope: Envelope) -> None:
        self._emit(PickAnswer(envelope.message))

    def record_press(self, action: str, command: str) -> None:
        """A pendant press recorded (`/rhino/pendant`): every command below records its own."""
        self.session_bus.pendant(action, command)

    # ------------------------------------------------------------ lifetime
    def start(self, open_pick_place: bool = True) -> None:
        """The robot's feed starts (a replay's clock plays); the motion side of pick and place is opened."""
        if open_pick_place:
            self.open_pick_place()
        self.robot.start()

    def open_pick_place(self, place_verifier=None) -> None:
        """Pick and place on this session's robot, with the calibration's block-top height."""
        self.robot.open_pick_place(self.calibration.block_top_cm, self._pick_busy,
                                   lambda progress: self._emit(PickProgress(progress)), place_verifier)

    def close(self) -> None:
        """Stop every run, close the robot and the camera (the recording is `finish_recording`'s)."""
        if self._closed:
            return
        self._closed = True
        self.programs.stop_player()
        self.camera.stop()
        self._outcomes.close()
        self.robot.close()

    def stop_runs(self) -> None:
        """Stop whatever runs on the arm (a program, a Hanoi run, a pick and place) and halt the
        motion: not an e-stop, later commands still run (a signal's stop, a client's stop)."""
        self.programs.stop_player()
        robot = self.robot
        if robot.hanoi_running and robot.hanoi is not None:
            robot.hanoi.stop()
        if robot.pick_place is not None and robot.pick_place.running:
            robot.pick_place.stop()
        if self.mode.may_act:
            self.robot.service.stop_motion()

    def start_recording(self, on_error: Callable[[str], None] | None = None) -> list[str]:
        """Record the bus into the settings' folder; returns notices (none in a replay or a station watched)."""
        settings = self.settings
        return self.session_bus.start_recording(settings.record_dir, settings.port_url or "simulator",
                                                on_error=on_error)

    def finish_recording(self) -> tuple[Path | None, str]:
        return self.session_bus.finish_recording()

    def connect(self, url: str, protocol: str) -> None:
        """Another controller in this one's place (RhinoError, nothing changed, if it cannot open).
        A replay left for a live robot is a live session from now on."""
        self.programs.stop_player()
        self.robot.connect(url, protocol)
        self.mode = mode_for(self.robot)

    # ------------------------------------------------------------ the arbiter: one run at a time
    def run_on_arm(self, asking: str) -> str | None:
        """The run other than `asking` ("a program", "the Tower of Hanoi", "a pick and place")
        that is on the arm now, by name, or None: one run at a time."""
        player = self.programs.player
        runs = ((PROGRAM_RUN, player is not None and player.state.state in ("running", "paused")),
                (HANOI_RUN, self.robot.hanoi_running),
                (PICK_PLACE_RUN, self.robot.pick_place_running))
        return next((name for name, on_arm in runs if on_arm and name != asking), None)

    def arm_busy(self, asking: str) -> str | None:
        """Why `asking` may not start now (another run is on the arm), or None."""
        other = self.run_on_arm(asking)
        return None if other is None else f"{other} is running on the arm: stop it (or let it finish) first; nothing moved"

    def _pick_busy(self) -> str | None:
        return self.run_on_arm(PICK_PLACE_RUN)

    # ------------------------------------------------------------ the pendant (lab 1)
    def jog(self, motor: str, counts: int) -> str:
        """Jog `motor` by `counts`, cut at the joint limit (the one way in: every caller is
        clamped); returns what stopped it short ("" nothing). `wait_jogs` waits for the motion.

        >>> from rhino.config import load_default_config
        >>> from app.lab.settings import AppSettings
        >>> lab = LabSession(load_default_config(), AppSettings(sim_clock="fast", record=False)); lab.start()
        >>> lab.jog("F", 10_000)
        'jog F +10000: stopped at theta1 limit 160 deg'
        >>> lab.wait_jogs(60.0), lab.close()
        (True, None)
        """
        self.record_press("jog", f"jog {motor} {counts:+d}")
        self.programs.note_action(None)
        return self.robot.jog(motor, counts)

    def wait_jogs(self, timeout_s: float | None = None) -> bool:
        """Wait until the jogs sent and waiting are done (False: not within `timeout_s`)."""
        return self.robot.wait_jogs(timeout_s)

    def cartesian_jog(self, axis: str, amount: float) -> str:
        """Move the tool `amount` cm along world x, y or z (or pitch it `amount` deg); why not, or ""."""
        self.record_press("cartesian", f"cartesian {axis} {amount:+g}")
        self.programs.note_action(None)
        return self.robot.cartesian_jog(axis, amount)

    def take_jog_trim_note(self) -> str:
        """Once a hold: a held key outran the arm and presses were left out ("" otherwise)."""
        return self.robot.take_jog_trim_note()

    def hard_home(self) -> Future:
        """To the limit switches, counts zeroed; not a program step (as on the pendant)."""
        self.record_press("hard_home", "hard home")
        self.programs.note_hard_home()
        return self.robot.service.hard_home()

    def soft_home(self) -> Future:
        return self._storable("soft_home")

    def grip(self) -> Future:
        return self._storable("grip")

    def ungrip(self) -> Future:
        return self._storable("ungrip")

    def _storable(self, action: str) -> Future:
        """As on the pendant: the action, then enter stores it as a step of its own."""
        self.record_press(action, action.replace("_", " "))
        self.programs.note_action(action)
        future: Future = getattr(self.robot.service, action)()
        return future

    def move_to_angles(self, angles_deg: Sequence[float]) -> None:
        self.robot.move_to_angles(angles_deg)

    def move_to_counts(self, counts: Mapping[str, int]) -> Future:
        """Motors to absolute counts (the controller refuses a target past a joint limit: nothing sent)."""
        self.programs.note_action(None)  # no pendant key moves to counts: nothing pressed to record
        return self.robot.service.move_to(counts)

    def move_to_point(self, x_cm: float, y_cm: float, z_cm: float,
                      busy: Callable[[], str | None] | None = None) -> tuple[str, Future | None]:
        """The tool to a world point (a Foxglove client's target point): what was done or why
        not, and the move's Future (None when refused: a replay, a station watched, the e-stop,
        another run on the arm, a point out of reach). `busy` names a run the caller has on the
        arm (a station's demo); by default the session's own (`run_on_arm`)."""
        if not self.mode.may_act:
            return f"target point refused: {self.mode.refusal('a move to a point')}", None
        self.programs.note_action(None)
        return start_move_to_point(self.robot.service, x_cm, y_cm, z_cm, busy or (lambda: self.run_on_arm("")))

    def stop_motion(self) -> None:
        """Halt the motion now (not an e-stop: later commands still run); nothing where this
        session moves no arm."""
        if self.mode.may_act:
            self.robot.service.stop_motion()

    def reconnect(self) -> Future:
        """Open the controller's port again (after a lost one)."""
        return self.robot.service.reconnect()

    def store_step(self) -> Outcome:
        """Enter in learn mode: store what was done last (a gripper action or soft home), or
        else the current counts, once the arm is still."""
        self.record_press("store", "store")
        refusal = self.programs.refusal("storing a step")
        if refusal:
            return Outcome(False, refusal, "warning", logged=True)
        programs = self.programs
        if programs.pending_step is None and self.robot.moving:
            return Outcome(False, "the arm is still moving: wait for it to stop, then press enter (nothing stored)",
                           "warning")
        counts = self.robot.current_counts()
        same = programs.same_as_last(counts)
        if same is not None:
            n = len(programs.program.steps) + 1
            return Outcome(False, f"step {n} would be the same pose as step {same}: not stored "
                           "(jog the arm elsewhere first, or edit the program list)", "warning", logged=True)
        homed = programs.homed
        step = programs.store(counts)
        programs.homed = False
        if step is None:
            return Outcome(False)
        return Outcome(True, programs.store_note(step, homed), "warning" if homed else "information", logged=True)

    # ------------------------------------------------------------ the program (lab 1)
    def program_control(self, action: str) -> Outcome:
        """play | pause | step | stop the program; the player's states come as `ProgramChanged`."""
        self.record_press(action, action)
        if action in ("play", "step"):
            if not self.mode.may_act:
                self.mode.refuse(f"program {action}")  # the recorded program is shown, not played
                return Outcome(False)
            refusal = self.programs.refusal(f"program {action}")
            if refusal:
                return Outcome(False, refusal, "warning", logged=True)
            busy = self.arm_busy(PROGRAM_RUN)
            if busy:
                return Outcome(False, busy, "warning")
        # Live here: a read-only view's play and step were refused above (its pause and stop find no player).
        service = cast(RobotService, self.robot.service)
        notice = self.programs.control(action, service, self._program_changed,
                                       lambda text: self._emit(ProgramNote(text)))
        return Outcome(not notice, notice)

    def play(self) -> Outcome:
        return self.program_control("play")

    def pause(self) -> Outcome:
        return self.program_control("pause")

    def stop(self) -> Outcome:
        return self.program_control("stop")

    def _program_changed(self, state: PlayerState) -> None:
        self.programs.player_state = state
        self.session_bus.program(state)  # recorded here, for every caller
        self._emit(ProgramChanged(state))

    # ------------------------------------------------------------ Hanoi (lab 2)
    def prepare_hanoi(self, positions: HanoiPositions, blocks: int, start: int, dest: int,
                      towers: Towers | None = None) -> HanoiRunner:
        """A Hanoi run made and its listing recorded, not started (`runner.start()`); Refused when
        another run is on the arm or this session may not act."""
        if self.robot.hanoi_running:
            raise Refused("a Hanoi run is on: stop it first")
        busy = self.arm_busy(HANOI_RUN)
        if busy:
            raise Refused(busy)
        runner = self.robot.start_hanoi(positions, blocks, start, dest, self._hanoi_changed, towers=towers)
        self.session_bus.run_listing(RunListing("hanoi", HANOI_NAME, (), blocks, start, dest))
        return runner

    def run_hanoi(self, positions: HanoiPositions, blocks: int, start: int, dest: int,
                  towers: Towers | None = None) -> HanoiRunner:
        """`prepare_hanoi`, started: its states come as `HanoiChanged`."""
        runner = self.prepare_hanoi(positions, blocks, start, dest, towers)
        runner.start()
        return runner

    def _hanoi_changed(self, state: HanoiRunState) -> None:
        self.session_bus.program(state)
        self._emit(HanoiChanged(state))

    def reset_scene(self, start_base: int, block_count: int) -> str:
        """Restack the simulator's tower; why not ("" when done)."""
        busy = self.arm_busy("the scene reset")
        return f"reset scene: {busy}" if busy else self.robot.reset_scene(start_base, block_count)

    # ------------------------------------------------------------ e-stop
    def estop(self, already_halted: bool = False,
              on_answers: Callable[[Notices], None] | None = None) -> EstopOutcome:
        """Halt every motor (the program stops first); `already_halted`: the key's input thread
        halted it (app/estop_key.py), so it is only recorded. A watched station is asked, and
        its answers go to `on_answers` (from another thread)."""
        if already_halted:
            outcome = EstopOutcome(True, "E-STOP: every motor halted")
        else:
            self.programs.stop_player()
            outcome = self.mode.estop(on_answers)
        if outcome.halted_here:
            self.record_press(ESTOP_KEY, ESTOP_COMMAND)  # the timeline's e-stop marker (issue 15)
        return outcome

    def estop_now(self) -> bool:
        """On the e-stop key's input thread: halt now (plain objects only); False where this
        mode halts nothing here (a replay, a station watched: the key's action does theirs)."""
        if not self.mode.halts_here:
            return False
        self.robot.service.estop()  # first: the halt; then no next step of a program
        self.programs.stop_player()
        return True

    def clear_estop(self) -> str:
        """Clear the e-stop; what to say ("" nothing was on)."""
        return self.mode.clear_estop()


__all__ = ["HanoiChanged", "LabSession", "Outcome", "PickAnswer", "PickProgress", "ProgramChanged",
           "ProgramNote", "Refused"]
