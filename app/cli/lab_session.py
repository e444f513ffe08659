"""The headless robot commands' one session: app/lab/headless.py's `open_session`, with the
command line's recording (`--record-dir`, `--no-record`, `--live`, `--station`: app/cli/
recording_session.py) and its signals (Ctrl-C, SIGTERM, SIGHUP: app/cli/signals.py).

`hanoi`, `pick-place`, `station` and `status`/`move`/`jog`/`grip`/`ungrip`/`home` each
open it once (`cli_session`) and call one command of the session.
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

from app.cli.context import CliContext, CliError
from app.lab.headless import OpenedSession, open_session
from app.lab.settings import AppSettings
from rhino.config import RobotConfig
from rhino.errors import RhinoError

if TYPE_CHECKING:
    from app.lab.session import LabSession
    from app.network.live import LiveControls
    from rhino.sim import Simulator
    from vision.calibration.file import Calibration

POLL_S = 0.05  # a headless command's robot service polls this often (the app's: AppSettings.poll_s)


def port_url(args: argparse.Namespace) -> str:
    """The port to open; a bad `--port` is refused here, before anything is recorded or opened."""
    from app.lab.settings import robot_url
    from rhino.controller import check_port_url

    if args.port is not None:
        try:
            check_port_url(args.port, args.protocol)
        except RhinoError as exc:
            raise CliError(str(exc)) from None
    return robot_url(args.port, args.sim_clock)


def cli_settings(args: argparse.Namespace) -> AppSettings:
    """The session's settings from the command line (the recording is `record_session`'s, the
    camera the command's own)."""
    return AppSettings(port_url=args.port, protocol=args.protocol, sim_clock=args.sim_clock, record=False,
                       poll_s=POLL_S, camera="off")


@contextlib.contextmanager
def cli_session(
    ctx: CliContext, config: RobotConfig, *, command: str, source: str, failed: Callable[[RhinoError], str],
    port_label: str | None = None, controls: Callable[[LabSession], LiveControls] | None = None,
    busy: str = "", also_stop: Callable[[], None] | None = None, simulator: Simulator | None = None,
    pick_place: bool = False, calibration: Calibration | None = None,
) -> Iterator[OpenedSession]:
    """One session for the command `command` (as the recording names it; `source` names its
    line exchanges). A robot that cannot be opened is CliError(`failed(exc)`). `controls`: what a
    Foxglove client may do (default: the session's commands, `busy` naming the run);
    `also_stop`: called too when a stop signal comes (before the arm is stopped)."""
    from app.cli.live_cmds import session_controls
    from app.cli.recording_session import record_session
    from app.cli.signals import SignalStop

    args = ctx.args
    label = port_label or args.port or "simulator"

    def recorder(lab: LabSession):
        live = controls(lab) if controls is not None else session_controls(lab, (lambda: busy) if busy else None)
        return record_session(ctx, lab.bus, protocol=args.protocol, port=label, command=command, controls=live)

    def watcher(stop: Callable[[], None]) -> SignalStop:
        if also_stop is None:
            return SignalStop(stop)
        extra = also_stop
        return SignalStop(lambda: (extra(), stop()))

    with contextlib.ExitStack() as stack:
        try:
            opened = stack.enter_context(open_session(
                config, cli_settings(args), source=source, simulator=simulator, recorder=recorder,
                watcher=watcher, pick_place=pick_place, calibration=calibration))
        except RhinoError as exc:
            raise CliError(failed(exc)) from None
        yield opened
