"""What the app does with the robot: the glue between panes and the robot service.

A mixin of `RhinoLabApp`, kept apart so the shell file stays about layout and
messages. Every action goes through `RobotService`; refusals and failures come
back as events and show as notifications and log lines.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from textual.message import Message

from app.panes.pendant import PendantPane, PendantRequest
from rhino.arm import Arm
from rhino.controller import Controller
from rhino.encoders import JOINT_MOTORS
from rhino.errors import RhinoError
from rhino.player import PlayerState, ProgramPlayer
from rhino.program import Program, Step, load_program, save_program
from rhino.service import RobotService, RobotSnapshot


def describe_request(request: PendantRequest) -> str:
    if request.action == "jog":
        return f"jog {request.motor} {request.counts:+d}"
    if request.action == "cartesian":
        return f"cartesian {request.axis} {request.amount:+g}"
    return request.action.replace("_", " ")


@dataclass
class PlayerUpdate(Message):
    """The program player's state changed."""

    state: PlayerState


class RobotActions:
    """Mixed into the App: needs `config`, `settings`, `notify`, `log_line`, `query_one`."""

    def init_robot(self, controller: Controller | None, replay_path: Path | None = None) -> None:
        """A live robot (the controller), or a recording replayed in its place."""
        self.arm = Arm(self.config)
        self.controller = controller
        self.replay = None
        if replay_path is not None:
            from app.replay import ReplayService

            self.replay = self.service = ReplayService(replay_path, self.config, self.session.bus)
            # No bus listener here: the snapshots come from the bus already.
            self.service.add_listener(self.robot_listener)
        else:
            self.service = RobotService(controller, self.config, poll_s=self.settings.poll_s)
            self.service.add_listener(self.robot_listener)
            self.service.add_listener(self.session.robot_event)
            line = getattr(controller, "line", None)
            if line is not None:
                line.on_exchange = self.session.command
        self.latest: RobotSnapshot | None = None

    def init_program(self) -> None:
        self.saved_program = self.program = Program("untitled")
        self.pending_step: str | None = None  # a gripper action or soft home, for enter to store
        self.program_path: Path | None = None
        self.player: ProgramPlayer | None = None
        self.player_state: PlayerState | None = None

    def start_robot(self) -> None:
        self.service.start()

    def stop_robot(self) -> None:
        if self.player is not None:
            self.player.stop()
        self.service.close()

    # ------------------------------------------------------------ helpers
    def current_counts(self) -> dict[str, int] | None:
        snap = self.latest or self.service.snapshot()
        return dict(snap.status.counts) if snap else None

    def show_program(self) -> None:
        self.query_one(PendantPane).show_program(self.program, self.player_state)

    # ------------------------------------------------------------ e-stop
    def estop(self) -> None:
        if self.player is not None:
            self.player.stop()
        self.service.estop()
        if self.replay is not None:
            self.notify("replay paused (e-stop)")
            return
        self.log_line("[b red]E-STOP[/]: every motor halted")
        self.notify("E-STOP: every motor halted", severity="error", timeout=5)

    def clear_estop(self) -> None:
        if self.service.estopped:
            self.service.clear_estop()
            self.log_line("e-stop cleared")
            self.notify("e-stop cleared")

    # ------------------------------------------------------------ pendant
    def handle_pendant(self, request: PendantRequest) -> None:
        pane = self.query_one(PendantPane)
        action = request.action
        self.session.pendant(action, describe_request(request))
        if action == "jog":
            self.pending_step = None
            self.service.jog(request.motor, request.counts)
        elif action in ("grip", "ungrip", "soft_home"):
            # As on the pendant: the action, then ENTER stores it as a step of its own.
            self.pending_step = action
            getattr(self.service, action)()
        elif action == "hard_home":
            self.pending_step = None
            self.service.hard_home()
            if pane.learning:
                self.notify("hard home is not a program step (as on the pendant); soft home is")
        elif action == "store":
            self.store_step(pane.learning)
        elif action == "cartesian":
            self.pending_step = None
            self.cartesian_jog(request.axis, request.amount)
        elif action in ("play", "pause", "step", "stop"):
            self.player_control(action)

    def store_step(self, learning: bool) -> None:
        """Enter in learn mode: store what was done last (a gripper action or soft home),
        or else the current counts."""
        if not learning:
            self.notify("learn mode is off: press l first, then enter to store a step")
            return
        if self.pending_step is not None:
            kind, self.pending_step = self.pending_step, None
            self.add_step(Step(kind))
            return
        snap = self.latest
        if snap is not None and (snap.busy or snap.status.moving):
            self.notify("the arm is still moving: wait for it to stop, then press enter (nothing stored)",
                        severity="warning")
            return
        counts = self.current_counts()
        if counts is not None:
            self.add_step(Step.move({m: counts[m] for m in JOINT_MOTORS}))

    def add_step(self, step: Step) -> None:
        self.program = self.program.append(step)
        self.log_line(f"stored step {len(self.program.steps)}: {step.describe()}")
        self.show_program()

    @property
    def program_unsaved(self) -> bool:
        """Steps that would be lost: the program differs from the last one saved or loaded."""
        return bool(self.program.steps) and self.program != self.saved_program

    def unless_unsaved(self, then, what: str) -> None:
        """Run `then()` now, or after the user agrees to lose the unsaved steps."""
        if not self.program_unsaved:
            then()
            return
        from app.screens.confirm import ConfirmScreen

        n = len(self.program.steps)
        question = (f"The program has {n} unsaved step{'s' if n != 1 else ''}. {what} anyway? "
                    "(Save it first with the command palette, ctrl+p.)")
        self.push_screen(ConfirmScreen(question, yes=what), lambda yes: yes and then())

    def edit_program(self, action: str, index: int, offset: int = 0) -> None:
        counts = self.current_counts() or {}
        here = Step.move({m: counts[m] for m in JOINT_MOTORS if m in counts})
        try:
            if action == "delete":
                self.program = self.program.delete(index)
            elif action == "move":
                self.program = self.program.move_step(index, offset)
            elif action == "reteach":
                self.program = self.program.replace_step(index, here)
            elif action == "insert":
                self.program = self.program.insert(index, here)
        except RhinoError as exc:
            self.notify(str(exc), severity="warning")
            return
        self.log_line(f"program: {action} step {index + 1}")
        self.show_program()

    def cartesian_jog(self, axis: str, amount: float) -> None:
        pane = self.query_one(PendantPane)
        snap = self.latest
        if snap is None or snap.pose is None:
            pane.show_cartesian_error("no pose yet")
            return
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
            pane.show_cartesian_error(f"cartesian {axis} {amount:+g}: not sent: {exc}")
            return
        pane.show_cartesian_error("")
        self.service.move_to_angles(result.solution.angles_deg)

    def move_to_angles(self, angles_deg: Sequence[float], source: str) -> None:
        self.log_line(f"{source}: move to theta = ({', '.join(f'{a:.2f}' for a in angles_deg)})")
        self.service.move_to_angles(angles_deg)

    # ------------------------------------------------------------ programs
    def player_control(self, action: str) -> None:
        if action == "play":
            if not self.program.steps:
                self.notify("the program is empty: learn some steps first (l, then enter)")
                return
            if self.player is None or self.player.state.state in ("done", "stopped", "failed"):
                self.player = ProgramPlayer(self.service, self.program, self._player_changed)
            self.player.play()
        elif self.player is None:
            if action == "step" and self.program.steps:
                self.player = ProgramPlayer(self.service, self.program, self._player_changed)
                self.player.step()
            return
        elif action == "pause":
            if self.player.state.state == "paused":
                self.player.resume()
            else:
                self.player.pause()
        elif action == "step":
            if self.player.state.state in ("done", "stopped", "failed"):
                self.player = ProgramPlayer(self.service, self.program, self._player_changed)
            self.player.step()
        elif action == "stop":
            self.player.stop()

    def _player_changed(self, state: PlayerState) -> None:
        """From the player's thread, or the UI thread (pause): a message, safe from both."""
        self.post_message(PlayerUpdate(state))

    def _show_player_state(self, state: PlayerState) -> None:
        self.player_state = state
        self.session.program(state)
        self.show_program()
        if state.state in ("done", "stopped", "failed"):
            self.log_line(f"program {state.name}: {state.message}")
            if state.state == "failed":
                self.notify(state.message, severity="error", timeout=8)

    def load_program_file(self, path_text: str) -> None:
        path = Path(path_text).expanduser()
        try:
            program = load_program(path)
        except RhinoError as exc:
            self.notify(f"{exc}. Nothing was changed.", severity="error", timeout=10)
            self.log_line(f"[red]load failed: {exc}[/]")
            return
        self.program, self.program_path, self.player, self.player_state = program, path, None, None
        self.saved_program = program
        self.log_line(f"loaded {path} ({len(program.steps)} steps)")
        self.show_program()

    def save_program_file(self, path_text: str) -> None:
        path = Path(path_text).expanduser()
        # An untitled program takes its name from the file it is saved as.
        named = self.program if self.program.name != "untitled" else replace(self.program, name=path.stem)
        try:
            save_program(named, path)
        except RhinoError as exc:
            self.notify(str(exc), severity="error", timeout=10)
            return
        self.program = self.saved_program = named
        self.program_path = path
        self.show_program()
        self.log_line(f"saved {path} ({len(self.program.steps)} steps)")
        self.notify(f"saved {path}")

    def new_program(self) -> None:
        def forget() -> None:
            self.program, self.player, self.player_state = Program("untitled"), None, None
            self.saved_program, self.program_path = self.program, None
            self.show_program()

        self.unless_unsaved(forget, "Start a new program")

    # ------------------------------------------------------------ connection
    def connect_port(self, url: str, protocol: str) -> None:
        from dataclasses import replace

        from app.main import open_robot

        settings = replace(self.settings, port_url=url or None, protocol=protocol)
        try:
            controller = open_robot(self.config, settings)
        except RhinoError as exc:
            self.notify(f"cannot connect to {url}: {exc}", severity="error", timeout=10)
            self.log_line(f"[red]connect to {url} failed: {exc}[/]")
            return
        self.stop_robot()
        self.settings = settings
        self.init_robot(controller)
        self.start_robot()
        self.query_one("#session-header").robot_label = settings.robot_label
        self.show_program()
        self.log_line(f"connected to {settings.robot_label}")
