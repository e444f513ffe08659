"""The rhino-lab app: makes the plain objects, opens on the main screen, owns what is app-wide.

The App holds the session's plain objects (the session bus and its recording,
the robot link, the program session, the log) and hands them to
`MainScreen`, which does the layout, the redraw and the routing. What stays
here works over every screen: the e-stop and its clearing (priority keys,
so they work over a dialog too), help, quit and the command palette.

The e-stop key is also taken on the driver's input thread (`app/estop_key.py`):
its halt reaches the controller whatever the UI loop is doing; the key's
action on the loop then shows it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from textual import on
from textual.app import App
from textual.binding import Binding
from textual.driver import Driver

from app import keymap
from app.activity_log import ActivityLog
from app.calibration_session import CalibrationSession
from app.commands import RhinoCommands
from app.estop_key import EstopTap, tap_estop_key
from app.program_session import ProgramSession
from app.robot_link import RobotLink
from app.safe_text import markup_plain
from app.screens.main import MainScreen
from app.screens.messages import RecordingFinished
from app.session import SessionBus
from app.settings import AppSettings
from rhino.config import RobotConfig
from rhino.controller import Controller

if TYPE_CHECKING:
    from app.remote import RemoteStation


def exit_text(path: Path) -> str:
    """What the shell shows after the app ends.

    >>> exit_text(Path("/tmp/s.mcap"))
    'rhino-lab: recorded this session in /tmp/s.mcap'
    """
    return f"rhino-lab: recorded this session in {path}"


class RhinoLabApp(App[None]):
    # The wizards' sheets too: a screen's own CSS_PATH read on its first push reparses and
    # restyles the whole app (about a second of lag on first opening a wizard).
    CSS_PATH = ["rhino_app.tcss", "screens/world_wizard.tcss", "screens/intrinsics_wizard.tcss"]
    TITLE = "rhino-lab"
    # Every screen gets one of these classes by its width; app/rhino_app.tcss lays out
    # the narrow (80-column) and wide (200-column) terminals with them (issue 15).
    HORIZONTAL_BREAKPOINTS = [(0, "-narrow"), (100, "-normal"), (160, "-wide")]
    COMMANDS = App.COMMANDS | {RhinoCommands}
    BINDINGS = [
        Binding(keymap.ESTOP_KEY, "estop", "E-STOP", priority=True),
        Binding(keymap.ESTOP_CLEAR_KEY, "clear_estop", "Clear e-stop", priority=True),
        # Priority, over a pane's bindings; a pane's fields (app/widgets/field.py) leave `?` to it.
        Binding("question_mark", "help", "Help", priority=True),
        Binding("ctrl+q", "quit", "Quit", priority=True),
    ]

    def __init__(
        self, config: RobotConfig, settings: AppSettings, controller: Controller | None,
        replay_path: Path | None = None, remote: RemoteStation | None = None,
    ) -> None:
        super().__init__()
        self.config = config
        self.exit_message = ""
        self.session = SessionBus(config, settings.protocol)
        self.activity = ActivityLog(self.session, plain=markup_plain)  # outside text in it is escaped
        # RecordingError (a bad replay file) or RhinoError here, before the app runs.
        self.robot = RobotLink(config, settings, self.session, controller, replay_path, remote)
        self.programs = ProgramSession()
        self.calibration = CalibrationSession(settings.calibration_path, self.session.bus)  # loaded at mount
        self.main_screen = MainScreen(self.robot, self.programs, self.activity, self.calibration)
        self.estop_tap = EstopTap(self.estop_now)

    def _build_driver(self, headless: bool, inline: bool, mouse: bool, size: tuple[int, int] | None) -> Driver:
        """Textual's driver, whichever it picks, with the e-stop key taken on its input thread."""
        driver = super()._build_driver(headless, inline, mouse, size)
        tap_estop_key(driver, self.estop_tap)
        return driver

    def estop_now(self) -> bool:
        """On the input thread: halt the arm now, without the UI loop (plain objects only).

        False when there is no controller here (a replay, a watched station): the key's
        action on the loop does their e-stop.
        """
        if self.robot.watched is not None:
            return False
        self.robot.service.estop()  # first: the halt; then no next step of a program
        self.programs.stop_player()
        return True

    def get_default_screen(self) -> MainScreen:
        """The main screen is the first on the stack (and what `app.query` searches)."""
        return self.main_screen

    def on_unmount(self) -> None:
        # The screens are gone by now (the camera stopped with the main screen).
        self.programs.stop_player()
        self.robot.close()
        # A failed write (a full disk) was told when it happened: quitting still ends cleanly.
        path, problem = self.session.finish_recording()
        if problem:
            self.exit_message = f"rhino-lab: {problem}"
            self.activity.add(problem, "error")
        elif path is not None:
            self.exit_message = exit_text(path)
            self.activity.add(f"recording finished: {path}")

    @on(RecordingFinished)
    def _recording_finished(self, message: RecordingFinished) -> None:
        self.exit_message = exit_text(message.path)

    # ------------------------------------------------------------ app-wide actions
    def action_estop(self) -> None:
        self.main_screen.estop(sent=self.estop_tap.take_sent())

    def action_clear_estop(self) -> None:
        self.main_screen.clear_estop()

    def action_help(self) -> None:
        # Imported when first asked for: its Markdown widget (markdown-it) is not needed at start.
        from app.screens.help import HelpScreen

        if isinstance(self.screen, HelpScreen):
            self.screen.dismiss()  # `?` again closes it
            return
        self.push_screen(HelpScreen())

    async def action_quit(self) -> None:
        """Quit; unsaved program steps are asked about first."""
        self.main_screen.unless_unsaved(self.exit, "Quit")
