"""The command palette: every action of the app by name."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path

from textual.command import DiscoveryHit, Hit, Hits, Provider

from app.screens.prompt import PromptScreen


def _actions(app) -> list[tuple[str, str, Callable[[], None]]]:
    def ask_load() -> None:
        default = str(app.program_path or "program.toml")
        app.push_screen(
            PromptScreen(f"Load a program (TOML); relative paths are in {Path.cwd()}", [("file", default)], "Load"),
            lambda v: v and app.unless_unsaved(lambda: app.load_program_file(v[0]), "Load another program"),
        )

    def ask_save() -> None:
        default = str(app.program_path or "program.toml")
        app.push_screen(
            PromptScreen(f"Save the program (TOML); relative paths are in {Path.cwd()}", [("file", default)], "Save"),
            lambda v: v and app.save_program_file(v[0]),
        )

    def ask_connect() -> None:
        app.push_screen(
            PromptScreen(
                "Connect to a controller",
                [("port URL (/dev/ttyUSB0, socket://host:port, rhinosim://)", app.settings.port_url or "rhinosim://"),
                 ("protocol (mark3 or mark4)", app.settings.protocol)],
                "Connect",
            ),
            lambda v: v and app.connect_port(v[0].strip(), v[1].strip()),
        )

    svc = app.service
    out = [
        ("E-stop: halt every motor", "ctrl+e", app.estop),
        ("Clear the e-stop", "ctrl+r", app.clear_estop),
        ("Go hard home", "limit switches, counts zeroed", lambda: app.service.hard_home()),
        ("Go soft home", "every encoder to 0", lambda: app.service.soft_home()),
        ("Close the gripper (grip)", "", lambda: app.service.grip()),
        ("Open the gripper (ungrip)", "", lambda: app.service.ungrip()),
        ("Load a program", "TOML file", ask_load),
        ("Save the program", "TOML file, atomic", ask_save),
        ("New program", "forget the steps", app.new_program),
        ("Play the program", "p", partial(app.player_control, "play")),
        ("Stop the program", "escape", partial(app.player_control, "stop")),
        ("Connect to a port", "serial device, socket:// or rhinosim://", ask_connect),
        ("Reconnect to the controller", "after a lost port", lambda: app.service.reconnect()),
        ("Start recording", "a new MCAP file", app.start_recording),
        ("Stop recording", "finish the MCAP file", app.stop_recording),
        ("Help: the key map", "?", app.action_help),
    ]
    del svc
    out += getattr(app, "extra_commands", lambda: [])()
    return out


class RhinoCommands(Provider):
    async def discover(self) -> Hits:
        for name, help_text, callback in _actions(self.app):
            yield DiscoveryHit(name, callback, help=help_text)

    async def search(self, query: str) -> Hits:
        matcher = self.matcher(query)
        for name, help_text, callback in _actions(self.app):
            score = matcher.match(name)
            if score > 0:
                yield Hit(score, matcher.highlight(name), callback, help=help_text)
