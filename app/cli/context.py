"""What every subcommand shares: the loaded config, output and error reporting."""

from __future__ import annotations

import argparse
import json
import sys
from functools import cached_property
from pathlib import Path
from typing import Any

from rhino.config import RobotConfig, load_config, load_default_config
from rhino.errors import RhinoError
from rhino.text import visible

EXIT_FAILED = 2


def printable(text: object) -> str:
    """`text` for the terminal: every control character shown (`rhino.text.visible`), so an ESC
    or BEL in a file name, a recording or a station's name is printed, never obeyed; its lines
    and tabs kept, nothing cut (the command's output is the whole answer).

    >>> printable("wrote ]x.toml\\x1b]2;PWNED\\x07\\nnext\\tline")
    'wrote ]x.toml␛]2;PWNED␇\\nnext\\tline'
    """
    raw = text if isinstance(text, str) else str(text)
    # Each tab- or line-separated piece on its own; no piece is cut (an escape is at most 10 characters).
    return "\n".join("\t".join(visible(piece, 10 * len(piece) + 1) for piece in line.split("\t"))
                     for line in raw.split("\n"))


class CliError(Exception):
    """A refused or failed action: exit status 2 and the message."""


def refuse_output_conflict(target: Path, force: bool, writes: str, source: Path | None = None,
                           source_is: str = "the input file") -> None:
    """Refuse, before any work, an --out that would lose a file or cannot be written (CliError).

    `writes` names what goes there ("the calibration"), `source_is` the input
    that `target` must not be. The checks are rhino.files.output_conflict's.
    """
    from rhino.files import output_conflict

    conflict = output_conflict(target, source)
    if conflict is None:
        return
    reason, detail = conflict
    if reason == "folder":
        raise CliError(f"{target}: the folder {target.parent} does not exist")
    if reason == "unreadable":
        raise CliError(f"{target}: cannot write: {detail}")
    if reason == "non-file":
        raise CliError(f"{target}: {detail}, not a file (cannot write {writes} there)")
    if reason == "source":
        raise CliError(f"{target}: that is {source_is}; --out needs another file name")
    if not force:
        raise CliError(f"{target}: already exists; give --force to replace it")


def json_text(payload: Any) -> str:
    """Strict JSON: NaN or Infinity (which `json.dumps` writes by default, and no
    JSON reader takes) raise CliError instead. Every --json output goes through here.

    >>> json_text({"x": 1.5})
    '{"x": 1.5}'
    >>> json_text({"x": float("nan")})
    Traceback (most recent call last):
    app.cli.context.CliError: internal error: a result is not a finite number (nothing printed)
    """
    try:
        return json.dumps(payload, allow_nan=False)
    except ValueError:
        raise CliError("internal error: a result is not a finite number (nothing printed)") from None


def add_command(subparsers: argparse._SubParsersAction, name: str, handler, help: str,
                description: str) -> argparse.ArgumentParser:
    """A subcommand's parser, its handler set (what every `register` starts with)."""
    parser = subparsers.add_parser(name, help=help, description=description)
    parser.set_defaults(handler=handler)
    return parser


def number_in_range(text: str, convert: type, lo: float, hi: float, expected: str):
    """`text` as `convert` (int, float) within lo..hi, for an argparse `type=`; otherwise
    ArgumentTypeError quoting it with `expected` (what a right value looks like).

    >>> number_in_range("9000", int, 1, 65535, "expected a port")
    9000
    >>> number_in_range("x", float, 0.1, 30, "expected thumbnails a second")
    Traceback (most recent call last):
    argparse.ArgumentTypeError: 'x': expected thumbnails a second
    """
    try:
        value = convert(text)
    except ValueError:
        value = None
    if value is None or not lo <= value <= hi:
        raise argparse.ArgumentTypeError(f"{text!r}: {expected}")
    return value


class CliContext:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.json = bool(getattr(args, "json", False))

    @cached_property
    def config(self) -> RobotConfig:
        """The active robot: `--robot FILE` or the XR-4, with `--dh FILE`'s table if given."""
        try:
            cfg = load_config(self.args.robot) if self.args.robot else load_default_config()
            if self.args.dh:
                from rhino.model.robotica import load_robotica, to_dh_table

                cfg = cfg.with_dh(to_dh_table(load_robotica(self.args.dh)))
        except RhinoError as exc:
            raise CliError(str(exc)) from None
        return cfg

    def emit(self, payload: dict[str, Any], text: str) -> int:
        """Print JSON (with --json) or text; exit status 0."""
        if self.json:
            print(json_text(payload))
        else:
            print(printable(text))
        return 0

    def fail(self, message: str) -> int:
        if self.json:
            print(json_text({"error": message}))
        else:
            print(f"rhino-lab: {printable(message)}", file=sys.stderr)
        return EXIT_FAILED
