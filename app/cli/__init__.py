"""The `rhino-lab` command: the app by default, headless subcommands for scripts.

Global options (`--robot`, `--dh`, ...) come before the subcommand, the
subcommand's own options after it. Negative numbers work as positional values
(`rhino-lab fk 0 -30 45 90 0`) and `--` is honoured.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import NoReturn

from app.cli import (
    app_cmd,
    calibrate_cmds,
    controller_cmds,
    export_cmds,
    hanoi_cmds,
    kinematics_cmds,
    lab_cmds,
    live_cmds,
    model_cmds,
    pick_place_cmds,
    recording_cmds,
    recording_session,
    sim_cmds,
    station_session,
    vision_cmds,
)
from app.cli.context import EXIT_FAILED, CliContext, CliError, printable
from rhino.about import APP_NAME, app_version

# Each module adds its subcommands; a new feature adds a module here.
COMMAND_MODULES = [
    kinematics_cmds, model_cmds, controller_cmds, sim_cmds, hanoi_cmds, vision_cmds, calibrate_cmds,
    pick_place_cmds, recording_cmds, export_cmds, lab_cmds,
]


class UsageError(Exception):
    """The command line does not parse: argparse's message and the usage of the command."""

    def __init__(self, message: str, usage: str) -> None:
        super().__init__(message)
        self.usage = usage


class _Parser(argparse.ArgumentParser):
    """argparse that raises UsageError instead of printing usage and exiting.

    Subparsers are built with the same class, so every level reports through
    `main`, which can answer in JSON when `--json` is on the line.
    """

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}", self.format_usage().strip())


def wants_json(argv: Sequence[str]) -> bool:
    """True when `--json` stands anywhere among the options (before a `--`).

    >>> wants_json(["fk", "--json", "0"]), wants_json(["fk", "--", "--json"])
    (True, False)
    """
    for arg in argv:
        if arg == "--":
            return False
        if arg == "--json":
            return True
    return False


def add_global_options(parser: argparse.ArgumentParser | _SuppressedDefaults) -> None:
    """The options every command takes, before or after the command's name."""
    parser.add_argument(
        "--robot", metavar="FILE", help="robot config (TOML); default: the shipped XR-4"
    )
    parser.add_argument(
        "--dh",
        metavar="FILE",
        help="a Robotica DH file to use in place of the config's table (no joint limits then)",
    )
    recording_session.add_global_options(parser)
    controller_cmds.add_global_options(parser)
    vision_cmds.add_global_options(parser)
    live_cmds.add_global_options(parser)
    station_session.add_global_options(parser)


class _SuppressedDefaults:
    """Adds options to a command's parser with no defaults of their own.

    Given after the command, a global option overrides the value given
    before it (or the top-level default); not given, it leaves that alone.
    """

    def __init__(self, group: argparse._ArgumentGroup) -> None:
        self.group = group

    def add_argument(self, *names: str, **kwargs):
        kwargs["default"] = argparse.SUPPRESS
        return self.group.add_argument(*names, **kwargs)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="rhino-lab",
        description="The Rhino XR-4 lab bench. With no command, opens the terminal app. "
        "Global options may come before or after the command.",
    )
    add_global_options(parser)
    parser.add_argument("--version", action="version", version=f"{APP_NAME} {app_version()}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    app_cmd.add_calibration_option(parser)
    app_cmd.add_calibration_option(subparsers.add_parser("app", help="open the terminal app (the default)"),
                                   suppress=True)
    for module in COMMAND_MODULES:
        module.register(subparsers)
    for command in _leaf_parsers(parser):
        add_global_options(_SuppressedDefaults(command.add_argument_group("global options")))
    return parser


def _leaf_parsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    """The parsers that end a command line (`fk`, `dh show`, ...), below `parser`.

    A command with a handler of its own and subcommands (`sim`, `sim scene`) is both.
    """
    leaves = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                below = _leaf_parsers(sub)
                leaves += below + [sub] if below and sub.get_default("handler") else below or [sub]
    return leaves


def _attach_negative_values(argv: Sequence[str]) -> list[str]:
    """`--roi -10,0,9,9` as `--roi=-10,0,9,9`, for the options that allow it: argparse
    would take "-10,0,9,9" (not a plain number) for an unknown option.

    >>> _attach_negative_values(["vision", "a.png", "--roi", "-1,0,5,5", "--", "--roi", "-x"])
    ['vision', 'a.png', '--roi=-1,0,5,5', '--', '--roi', '-x']
    """
    options = {opt for module in COMMAND_MODULES for opt in getattr(module, "NEGATIVE_VALUE_OPTIONS", ())}
    out: list[str] = []
    for i, token in enumerate(argv):
        if token == "--":
            return out + list(argv[i:])
        if out and out[-1] in options and token[:1] == "-" and token[1:2].isdigit():
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out



def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(live_cmds.attach_live_port(_attach_negative_values(argv)))
    except UsageError as exc:
        return usage_failed(exc, json_output=wants_json(argv))
    ctx = CliContext(args)
    handler = getattr(args, "handler", None)
    try:
        if handler is None:
            from app.cli.app_cmd import run_app

            return run_app(ctx)
        return handler(args, ctx)
    except CliError as exc:
        return ctx.fail(str(exc))
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # The reader went away (`rhino-lab cat FILE | head`): stop quietly.
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


def usage_failed(exc: UsageError, *, json_output: bool) -> int:
    """Report a command line that does not parse: JSON with `--json`, else usage and message."""
    if json_output:
        print(json.dumps({"error": str(exc), "usage": exc.usage}))
    else:
        command = str(exc).split(":", 1)[0]  # "rhino-lab fk"
        print(f"{printable(exc)}\n(`{printable(command)} --help` shows the usage)", file=sys.stderr)
    return EXIT_FAILED
