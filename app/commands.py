"""The command palette: every action of the app by name.

The actions are the main screen's and its lab session's (the same commands
the keys call: a hard home from here is recorded as the pendant's); the
palette works over any screen, so the provider finds the main screen
through the app.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path

from textual.command import DiscoveryHit, Hit, Hits, Provider
from textual.widget import Widget
from textual.widgets import Button

from app import keymap
from app.panes.registry import PANES
from app.screens.main import MainScreen
from app.screens.prompt import PromptScreen


def help_screen():
    """The key map's screen; imported when first opened (its Markdown widget is not needed at start)."""
    from app.screens.help import HelpScreen

    return HelpScreen()


def _actions(screen: MainScreen) -> list[tuple[str, str, Callable[[], object]]]:
    app = screen.app
    robot, programs = screen.robot, screen.programs

    def ask_load() -> None:
        default = str(programs.path or "program.toml")
        app.push_screen(
            PromptScreen(f"Load a program (TOML; `lab1` finds lab1.toml); relative paths are in {Path.cwd()}", [("file", default)], "Load",
                         files_in=Path.cwd()),
            lambda v: v and screen.unless_unsaved(lambda: screen.load_program_file(v[0]), "Load another program"),
        )

    def ask_save() -> None:
        default = str(programs.path or "program.toml")
        app.push_screen(
            PromptScreen(f"Save the program (TOML); relative paths are in {Path.cwd()}", [("file", default)], "Save",
                         files_in=Path.cwd()),
            lambda v: v and screen.save_program_file(v[0]),
        )

    def ask_connect() -> None:
        app.push_screen(
            PromptScreen(
                "Connect to a controller",
                [("port URL (/dev/ttyUSB0, socket://host:port, rhinosim://)", robot.settings.port_url or "rhinosim://"),
                 ("protocol (mark3 or mark4)", robot.settings.protocol)],
                "Connect",
            ),
            lambda v: v and screen.connect_port(v[0].strip(), v[1].strip()),
        )

    # The session's commands, as the keys call them (recorded as the pendant's presses).
    lab = screen.lab
    return [
        ("E-stop: halt every motor", "ctrl+e", screen.estop),
        ("Clear the e-stop", "ctrl+r", screen.clear_estop),
        ("Go hard home", "limit switches, counts zeroed", lab.hard_home),
        ("Go soft home", "every encoder to 0", lab.soft_home),
        ("Close the gripper (grip)", "", lab.grip),
        ("Open the gripper (ungrip)", "", lab.ungrip),
        ("Load a program", "TOML file", ask_load),
        ("Save the program", "TOML file, atomic", ask_save),
        ("New program", "forget the steps", screen.new_program),
        ("Play the program", "p", partial(screen.player_control, "play")),
        ("Stop the program", "escape", partial(screen.player_control, "stop")),
        ("Program: a grip that closes on nothing stops the play / is noted and the play goes on",
         "default: stop", screen.toggle_go_on_after_missed_grip),
        ("Acknowledge a slip's warning", f"{keymap.SLIP_ACK_KEY}; the counts stay off until a hard home",
         screen.acknowledge_slip),
        ("Connect to a port", "serial device, socket:// or rhinosim://", ask_connect),
        ("Reconnect to the controller", "after a lost port", lab.reconnect),
        ("Start recording", "a new MCAP file", screen.start_recording),
        ("Stop recording", "finish the MCAP file", screen.stop_recording),
        ("Calibrate the camera to the table (world wizard, lab 6.4.2)", keymap.WORLD_WIZARD_KEY,
         partial(screen.action_open_wizard, "world")),
        ("Calibrate the lens (intrinsics wizard, chessboard)", keymap.INTRINSICS_WIZARD_KEY,
         partial(screen.action_open_wizard, "intrinsics")),
        ("Help: the key map", "?", lambda: app.push_screen(help_screen())),
        # The timeline and the plot (issue 15, part B).
        ("Show / hide the joint-angle plot", keymap.PLOT_KEY, screen.action_toggle_plot),
        ("Replay: next marker on the timeline", keymap.TIMELINE_NEXT_KEY, partial(screen.action_timeline_marker, 1)),
        ("Replay: previous marker on the timeline", keymap.TIMELINE_PREVIOUS_KEY,
         partial(screen.action_timeline_marker, -1)),
        # Part C (issue 15): exports.
        ("Export the replay window", f"{keymap.EXPORT_WINDOW_KEY}: CSVs of the main topics and the frames, "
         "of the timeline's window", screen.action_export_window),
        *_every_pane_action(screen),
    ]


# ------------------------------------------------------------ issue 15: every action from everywhere
# The panes' own actions, by name: pane switching, Hanoi, FK/IK Move, the vision toggles, the
# pendant's keys (not the jog keys: a palette entry a count is no way to jog).
_PENDANT_SKIP = {"jog", "cartesian"}


def _press(screen: MainScreen, pane: str, button: str) -> Callable[[], None]:
    """Show the pane, then press its button (a disabled one says so: the pane tells why)."""
    def press() -> None:
        screen.action_show_pane(pane)
        widget = screen.query_one(button, Button)
        if widget.disabled:
            screen.notify(f"{widget.label} is not available now: see the {pane} pane", severity="warning")
        widget.press()
    return press


def _pane_action(screen: MainScreen, pane_id: str, pane: Widget, action: str) -> Callable[[], object]:
    def run() -> object:
        screen.action_show_pane(pane_id)
        return pane.run_action(action)  # a coroutine: the palette awaits it
    return run


def _every_pane_action(screen: MainScreen) -> list[tuple[str, str, Callable[[], object]]]:
    out: list[tuple[str, str, Callable[[], object]]] = [
        (f"Show the {spec.title} pane", f"F{n}", partial(screen.action_show_pane, spec.pane_id))
        for n, spec in enumerate(PANES, start=1)
    ]
    out += [
        ("Hanoi: run", "from the chosen base, or the towers as they stand", _press(screen, "hanoi", "#hanoi-run")),
        ("Hanoi: pause", "after the current motion", _press(screen, "hanoi", "#hanoi-pause")),
        ("Hanoi: resume", "", _press(screen, "hanoi", "#hanoi-resume")),
        ("Hanoi: stop", "halts the motion now", _press(screen, "hanoi", "#hanoi-stop")),
        ("Hanoi: reset the scene (simulator)", "restack the tower at the chosen base",
         _press(screen, "hanoi", "#hanoi-reset")),
        ("Kinematics: FK Move", "send the arm to the typed angles", _press(screen, "kinematics", "#fk-move")),
        ("Kinematics: IK Move", "send the arm to the chosen solution", _press(screen, "kinematics", "#ik-move")),
        ("Kinematics: export the lab 3 report (CSV)", "the path in its field",
         _press(screen, "kinematics", "#fk-export")),
    ]
    for spec in PANES:
        pane = screen.query_one(f"#{spec.pane_id}").children[0] if screen.is_mounted else None
        if spec.pane_id not in ("vision", "pendant") or pane is None:
            continue
        for binding in type(pane).BINDINGS:
            action = binding.action
            if action.split("(")[0] in _PENDANT_SKIP or "cursor" in action or not binding.description:
                continue
            out.append((f"{spec.title}: {binding.description}", binding.key.split(",")[0],
                        _pane_action(screen, spec.pane_id, pane, action)))
    return out


class RhinoCommands(Provider):
    def _main_screen(self) -> MainScreen | None:
        return next((s for s in self.app.screen_stack if isinstance(s, MainScreen)), None)

    def _commands(self) -> list[tuple[str, str, Callable[[], object]]]:
        screen = self._main_screen()
        return _actions(screen) if screen is not None else []

    async def discover(self) -> Hits:
        for name, help_text, callback in self._commands():
            yield DiscoveryHit(name, callback, help=help_text)

    async def search(self, query: str) -> Hits:
        matcher = self.matcher(query)
        for name, help_text, callback in self._commands():
            score = matcher.match(name)
            if score > 0:
                yield Hit(score, matcher.highlight(name), callback, help=help_text)
