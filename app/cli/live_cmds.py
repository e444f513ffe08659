"""`--live [PORT]`, `--live-host HOST`, `--live-control`, `--live-token TOKEN`, `--live-origin
ORIGIN`: serve the session's bus to Foxglove while it runs.

Watching is open (from no Origin, the Foxglove web app, localhost and each
`--live-origin`); moving the arm from a client needs `--live-control`, or with
`--live-token TOKEN` a client whose URL has ?token=TOKEN. The app and
every command pass these to one `LiveServer` (`start_live`), where the checks live.

Global options, before the command (`rhino-lab --live hanoi ...`, `rhino-lab --live 9000`).
The app and every command that records a session (`record_session`) serve
while they run; the server's address goes to stderr, so --json output stays clean.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING

from app.cli.context import CliContext, CliError, number_in_range, printable

if TYPE_CHECKING:
    from app.network.live import LiveControls, LiveServer
    from rhino.topics.bus import Bus

DEFAULT_PORT = 8765  # app.network.live.DEFAULT_PORT (not imported: the CLI loads no SDK to parse)
LIVE_OPTION = "--live"


def live_port(text: str) -> int:
    """`--live PORT`: a TCP port 1..65535.

    >>> live_port("9000")
    9000
    >>> live_port("0")
    Traceback (most recent call last):
    argparse.ArgumentTypeError: '0': expected a TCP port number 1-65535 (default 8765)
    """
    return number_in_range(text, int, 1, 65535, f"expected a TCP port number 1-65535 (default {DEFAULT_PORT})")


def add_global_options(parser) -> None:
    parser.add_argument(
        LIVE_OPTION, metavar="PORT", type=live_port, nargs="?", const=DEFAULT_PORT,
        help=f"serve every topic to Foxglove on ws://HOST:PORT while this runs (default port {DEFAULT_PORT})",
    )
    parser.add_argument(
        "--live-host", metavar="HOST",
        help="the address --live binds to (default 127.0.0.1: this machine only; 0.0.0.0 for every network)",
    )
    parser.add_argument(
        "--live-control", action="store_true",
        help="let a --live client move the arm (its /rhino/target_point); off: watch only (the e-stop works)",
    )
    parser.add_argument(
        "--live-token", metavar="TOKEN", type=live_token,
        help="let only a --live client whose URL has ?token=TOKEN move the arm (ws://HOST:PORT/?token=TOKEN; "
             "8 or more of A-Z a-z 0-9 . _ ~ -); others watch",
    )
    parser.add_argument(
        "--live-origin", metavar="ORIGIN", type=live_origin, action="append", default=[],
        help="a web origin (https://host[:port]) allowed to connect to --live besides the Foxglove app's "
             "and localhost's (repeatable)",
    )


def live_token(text: str) -> str:
    """`--live-token TOKEN`: what a client puts in its URL (?token=TOKEN) to move the arm.

    >>> live_token("lab-4-bench-2")
    'lab-4-bench-2'
    >>> live_token("abc")
    Traceback (most recent call last):
    argparse.ArgumentTypeError: a token of 3 characters; expected 8 to 128 of A-Z a-z 0-9 . _ ~ - (it goes in a URL)
    """
    import argparse
    import re

    if not re.fullmatch(r"[A-Za-z0-9._~-]{8,128}", text, re.ASCII):
        shown = f"a token of {len(text)} characters" if len(text) < 8 or len(text) > 128 else "a token with other characters"
        raise argparse.ArgumentTypeError(f"{shown}; expected 8 to 128 of A-Z a-z 0-9 . _ ~ - (it goes in a URL)")
    return text


def live_origin(text: str) -> str:
    """`--live-origin ORIGIN`: scheme://host[:port].

    >>> live_origin("https://lab.example.org/")
    'https://lab.example.org'
    >>> live_origin("*")
    Traceback (most recent call last):
    argparse.ArgumentTypeError: '*' is not an origin; expected scheme://host[:port] such as https://lab.example.org or http://10.0.0.5:8080
    """
    import argparse

    from app.network.live_door import parse_origin  # a small module: no SDK loaded to parse

    try:
        return parse_origin(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def attach_live_port(argv: Sequence[str]) -> list[str]:
    """`--live` takes a PORT only when a number follows it; otherwise the next word is the command.

    >>> attach_live_port(["--live", "hanoi", "--blocks", "3"])
    ['--live=8765', 'hanoi', '--blocks', '3']
    >>> attach_live_port(["--live", "9000", "jog", "B", "10"])
    ['--live=9000', 'jog', 'B', '10']
    >>> attach_live_port(["fk", "--", "--live"])
    ['fk', '--', '--live']
    """
    out: list[str] = []
    for i, token in enumerate(argv):
        if token == "--":
            return out + list(argv[i:])
        if out and out[-1] == LIVE_OPTION:
            if token.isdigit():
                out[-1] = f"{LIVE_OPTION}={token}"
                continue
            out[-1] = f"{LIVE_OPTION}={DEFAULT_PORT}"
        out.append(token)
    if out and out[-1] == LIVE_OPTION:
        out[-1] = f"{LIVE_OPTION}={DEFAULT_PORT}"
    return out


def start_live(ctx: CliContext, bus: Bus, controls: LiveControls | None = None) -> LiveServer | None:
    """The live server of `--live`, started on `bus` (None without --live); CliError if it cannot start."""
    port = getattr(ctx.args, "live", None)
    if port is None:
        return None
    from app.network.live import DEFAULT_HOST, LiveControls, LiveError, LiveServer, control_mode

    host = getattr(ctx.args, "live_host", None) or DEFAULT_HOST
    control = bool(getattr(ctx.args, "live_control", False))
    token = getattr(ctx.args, "live_token", None)
    server = LiveServer(bus, ctx.config, host=host, port=port, controls=controls or LiveControls(),
                        control=control, token=token, origins=getattr(ctx.args, "live_origin", None) or ())
    try:
        server.start()
    except LiveError as exc:
        raise CliError(str(exc)) from None
    print(f"rhino-lab: serving this session to Foxglove on {printable(server.url)} "
          f"(docs/foxglove-layout.json is a layout for it); {control_mode(control, token is not None)}", file=sys.stderr)
    return server


@contextlib.contextmanager
def live_session(ctx: CliContext, bus: Bus, controls: LiveControls | None = None) -> Iterator[LiveServer | None]:
    """Serve `bus` for the duration of a `with` block (nothing without --live)."""
    server = start_live(ctx, bus, controls)
    try:
        yield server
    finally:
        if server is not None:
            server.stop()


def service_controls(service, busy=None) -> LiveControls:
    """A client's target point, its move's stop and the e-stop on a bare `RobotService` (a
    server with no lab session: the live server's own tests)."""
    from app.network.live import LiveControls
    from rhino.tasks.target_point import start_move_to_point

    return LiveControls(target_point=lambda x, y, z: start_move_to_point(service, x, y, z, busy),
                        stop_motion=service.stop_motion, estop=service.estop)


def session_controls(lab, busy=None, after_estop=None) -> LiveControls:
    """A client's target point, its move's stop and the e-stop through the lab session's commands
    (the headless commands and the app): refused as the session's mode says (a replay moves
    nothing). `busy` names a run the caller has on the arm; `after_estop` runs after the halt
    (the app's UI follow-up)."""
    from app.network.live import LiveControls

    def estop() -> None:
        if not lab.estop_now():  # a replay or a station watched: nothing to halt here
            return
        if after_estop is not None:
            after_estop()

    return LiveControls(target_point=lambda x, y, z: lab.move_to_point(x, y, z, busy),
                        stop_motion=lab.stop_motion, estop=estop)


def app_controls(app) -> LiveControls:
    """A client's target point and e-stop in the app: the e-stop halts the arm at once (any
    thread) and then does on the UI thread all that ctrl+e does (the program stops, the
    timeline's marker, the banner)."""
    import threading

    def on_the_ui() -> None:
        # call_from_thread waits for the UI: never in the server's callback thread.
        threading.Thread(target=lambda: app.call_from_thread(app.main_screen.estop), daemon=True,
                         name="live-estop").start()

    return session_controls(app.lab, after_estop=on_the_ui)
