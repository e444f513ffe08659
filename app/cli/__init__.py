"""The `rhino-lab` command: the app by default, headless subcommands for scripts.

Global options (`--robot`, `--dh`, ...) come before the subcommand, the
subcommand's own options after it. Negative numbers work as positional values
(`rhino-lab fk 0 -30 45 90 0`) and `--` is honoured.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from app.cli import (
    controller_cmds,
    hanoi_cmds,
    kinematics_cmds,
    model_cmds,
    recording_cmds,
    vision_cmds,
)
from app.cli.context import CliContext, CliError

# Each module adds its subcommands; a new feature adds a module here.
COMMAND_MODULES = [kinematics_cmds, model_cmds, controller_cmds, hanoi_cmds, vision_cmds, recording_cmds]


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rhino-lab")
    except PackageNotFoundError:
        return "(not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rhino-lab",
        description="The Rhino XR-4 lab bench. With no command, opens the terminal app.",
    )
    parser.add_argument(
        "--robot", metavar="FILE", help="robot config (TOML); default: the shipped XR-4"
    )
    parser.add_argument(
        "--dh",
        metavar="FILE",
        help="a Robotica DH file to use in place of the config's table (no joint limits then)",
    )
    recording_cmds.add_global_options(parser)
    controller_cmds.add_global_options(parser)
    vision_cmds.add_global_options(parser)
    parser.add_argument("--version", action="version", version=f"rhino-lab {_version()}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.add_parser("app", help="open the terminal app (the default)")
    for module in COMMAND_MODULES:
        module.register(subparsers)
    return parser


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
    parser = build_parser()
    args = parser.parse_args(_attach_negative_values(sys.argv[1:] if argv is None else argv))
    ctx = CliContext(args)
    handler = getattr(args, "handler", None)
    try:
        if handler is None:
            from app.main import run_app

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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
