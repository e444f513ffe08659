"""The rhino-lab app over one lab session: opens on the main screen, owns what is app-wide.

The App holds the `LabSession` (app/lab/session.py: the session bus and its
recording, the robot link, the program session, the calibration, the log; its
mode) and hands it to `MainScreen`, which does the layout, the redraw and
translates keys and clicks into the session's commands. What stays
here works over every screen: the e-stop and its clearing (priority keys,
so they work over a dialog too), help, quit and the command palette.

The e-stop key is also taken on the driver's input thread (`app/estop_key.py`):
its halt reaches the controller whatever the UI loop is doing; the key's
action on the loop then shows it.
"""

from __future__ import annotations

from pathlib import Path

from textual import on
from textual.app import App
from textual.binding import Binding
from textual.driver import Driver

from app import keymap
from app.commands import RhinoCommands
from app.estop_key import EstopTap, tap_estop_key
from app.lab.session import LabSession
from app.screens.main import MainScreen
from app.screens.messages import RecordingFinished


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

    def __init__(self, lab: LabSession) -> None:
        super().__init__()
        self.lab = lab
        self.config = lab.config
        self.exit_message = ""
        # The session's parts, by the names the screens and the tests use.
        self.session = lab.session_bus
        self.activity = lab.activity
        self.robot = lab.robot
        self.programs = lab.programs
        self.calibration = lab.calibration  # loaded at mount
        self.main_screen = MainScreen(lab)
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
        return self.lab.estop_now()

    def get_default_screen(self) -> MainScreen:
        """The main screen is the first on the stack (and what `app.query` searches)."""
        return self.main_screen

    def on_unmount(self) -> None:
        # The screens are gone by now (the camera stopped with the main screen).
        self.lab.close()
        # A failed write (a full disk) was told when it happened: quitting still ends cleanly.
        path, problem = self.lab.finish_recording()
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
