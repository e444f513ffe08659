"""Session recording for the commands that talk to a robot: `--record-dir DIR` and `--no-record`.

`record_session` is what such a command wraps itself in: it records the
bus (and, with `--live` or `--station`, serves or publishes it) for as long
as the command runs and prints the recording's path on exit.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

from app.cli.context import CliContext, CliError, printable

if TYPE_CHECKING:
    from app.network.live import LiveControls
    from recordings.session import SessionRecording
    from rhino.topics.bus import Bus


def add_global_options(parser: argparse.ArgumentParser) -> None:
    """`--record-dir DIR` and `--no-record`, given before the command like `--robot`."""
    parser.add_argument(
        "--record-dir",
        metavar="DIR",
        help="where session recordings go (default: the user data folder, see `info --help`)",
    )
    parser.add_argument(
        "--no-record", action="store_true", help="do not record this session"
    )


def record_dir_from_args(args: argparse.Namespace) -> Path | None:
    """The folder to record into, or None with `--no-record`."""
    from recordings.session import default_record_dir

    if getattr(args, "no_record", False):
        return None
    given = getattr(args, "record_dir", None)
    return Path(given).expanduser() if given else default_record_dir()


@contextlib.contextmanager
def record_session(
    ctx: CliContext, bus: Bus, *, protocol: str, port: str, command: str = "",
    controls: LiveControls | None = None,
) -> Iterator[SessionRecording]:
    """Record `bus` for the duration of a `with` block; print the path when it ends.

    The path goes to stderr so that a command's JSON on stdout stays clean. With
    `--live`, the bus is served to Foxglove for as long (`controls`: what a client may do).
    """
    from app.cli.live_cmds import start_live
    from app.cli.station_session import check_station_options, start_station
    from recordings.errors import RecordingError
    from recordings.session import SessionInfo, start_session_recording

    check_station_options(ctx)  # a bad --station / --zenoh is refused before anything is recorded
    live = start_live(ctx, bus, controls)  # a taken port is refused before anything is recorded
    try:
        session = start_session_recording(
            record_dir_from_args(ctx.args), bus, ctx.config, SessionInfo(protocol, port, command),
            # A full disk ends the recording, not the command: said at once (the recorder's thread).
            on_error=lambda text: print(f"rhino-lab: recording stopped: {text}; the command goes on",
                                        file=sys.stderr),
        )
    except RecordingError as exc:
        if live is not None:
            live.stop()
        raise CliError(str(exc)) from None
    for result in session.recovered:
        print(f"rhino-lab: {printable(result.describe())}", file=sys.stderr)
    for problem in session.problems:
        print(f"rhino-lab: could not recover: {printable(problem)}", file=sys.stderr)
    estop = controls.estop if controls is not None else None
    try:
        station = start_station(ctx, bus, robot=port, estop=(lambda sender: estop()) if estop else None,
                                recording=lambda: session.label)
    except CliError:
        if live is not None:
            live.stop()
        session.stop()
        raise
    try:
        yield session
    finally:
        if station is not None:
            station.stop()
        if live is not None:
            live.stop()
        try:
            path = session.stop()
        except RecordingError as exc:
            print(f"rhino-lab: {printable(exc)}", file=sys.stderr)
        else:
            if path is not None and session.problem:
                from app.lab.session_bus import stopped_early_text

                print(f"rhino-lab: {printable(stopped_early_text(path, session.problem))}", file=sys.stderr)
            elif path is not None:
                print(f"rhino-lab: recorded this session in {printable(path)}", file=sys.stderr)
