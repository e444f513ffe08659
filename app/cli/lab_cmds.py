"""A lab room on Zenoh (issue 17): `--station NAME` with `--zenoh ENDPOINT` or `--zenoh-config FILE`
on the app and every robot command, and the commands `router` and `classroom`.

A station publishes its session's bus under `rhino/<station>/...` for as long
as the command (or the app) runs; see app/network/station.py for what crosses
the network and docs/ARCHITECTURE.md ("A lab room") for the key layout and
how to run the router.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

from app.cli.context import CliContext, CliError, add_command, number_in_range, printable
from app.network.lab_net import DEFAULT_LISTEN  # plain Python: zenoh is imported only by a session

if TYPE_CHECKING:
    from app.network.lab_net import NetOptions
    from app.network.station import StationPublisher
    from rhino.topics.bus import Bus



def camera_hz(text: str) -> float:
    """`--station-camera-hz HZ`: 0.1 .. 30 thumbnails a second.

    >>> camera_hz("2")
    2.0
    >>> camera_hz("0")
    Traceback (most recent call last):
    argparse.ArgumentTypeError: '0': expected thumbnails a second, 0.1 to 30 (default 2)
    """
    return number_in_range(text, float, 0.1, 30, "expected thumbnails a second, 0.1 to 30 (default 2)")


def add_global_options(parser) -> None:
    parser.add_argument("--station", metavar="NAME",
                        help="publish this session as station NAME of a lab room (needs --zenoh or --zenoh-config)")
    parser.add_argument("--zenoh", metavar="ENDPOINT",
                        help="the lab's Zenoh router, e.g. tcp/192.168.1.10:7447 (`rhino-lab router` runs one)")
    parser.add_argument("--zenoh-config", metavar="FILE",
                        help="a Zenoh config file (JSON5): the lab's user/password or TLS certificates, endpoints")
    parser.add_argument("--station-camera-hz", metavar="HZ", type=camera_hz,
                        help="camera thumbnails a second on the network (default 2; the recording keeps every frame)")


def net_options(ctx: CliContext, *, station: bool) -> NetOptions | None:
    """The lab-room options of the command line (None: no --station for a station; CliError if
    they do not fit together). Imports no zenoh."""
    from app.network.lab_net import NetError, NetOptions, check_endpoint, check_station_name

    args = ctx.args
    name = getattr(args, "station", None)
    endpoint = getattr(args, "zenoh", None)
    config = getattr(args, "zenoh_config", None)
    if station and name is None:
        if endpoint or config:
            raise CliError("--zenoh and --zenoh-config need --station NAME on a robot command "
                           "(the name the classroom shows, e.g. --station bench3)")
        return None
    if name is not None and not (endpoint or config):
        raise CliError(f"--station {name}: give the lab's router with --zenoh ENDPOINT "
                       "(e.g. tcp/192.168.1.10:7447) or --zenoh-config FILE")
    try:
        if name is not None:
            check_station_name(name)
        if endpoint is not None:
            check_endpoint(endpoint)
    except NetError as exc:
        raise CliError(str(exc)) from None
    path = Path(config).expanduser() if config else None
    if path is not None and not path.is_file():
        raise CliError(f"--zenoh-config {config}: no such file (expected a Zenoh config file, JSON5)")
    hz = getattr(args, "station_camera_hz", None)
    return NetOptions(station=name if station else None, endpoint=endpoint, config_path=path,
                      **({"thumbnail_hz": hz} if hz else {}))


def check_station_options(ctx: CliContext, *, live_name: bool = True) -> NetOptions | None:
    """The station's options, checked whole (the config file parsed; with `live_name`, the name
    not already live on the router) before anything is opened, recorded or moved; CliError says
    what is wrong."""
    options = net_options(ctx, station=True)
    if options is not None:
        from app.network.lab_net import NetError, session_config
        from app.network.station import refuse_a_live_name

        try:
            session_config(options, "peer")
            if live_name:
                refuse_a_live_name(options)
        except NetError as exc:
            raise CliError(str(exc)) from None
    return options


def start_station(ctx: CliContext, bus: Bus, *, robot: str, estop: Callable[[str], None] | None,
                  recording: Callable[[], str], log: Callable[[str, str], None] | None = None,
                  ) -> StationPublisher | None:
    """The station of `--station`, publishing `bus` (None without it); CliError if it cannot start.
    `estop(sender)` stops the arm (None: a command with no arm, whose e-stops are only logged);
    `log(text, level)` tells the station's user of a remote e-stop (None: on the bus's /log)."""
    options = check_station_options(ctx, live_name=False)  # the publisher's start asks again, at once
    if options is None:
        return None
    from app.network.lab_net import NetError
    from app.network.station import StationPublisher

    publisher = StationPublisher(bus, options, robot=robot, estop=estop or (lambda sender: None),
                                 recording=recording, log=log)
    try:
        publisher.start()
    except NetError as exc:
        raise CliError(str(exc)) from None
    where = options.endpoint or str(options.config_path)
    print(f"rhino-lab: station {printable(options.station)} on the lab's network ({printable(where)}); "
          "the classroom sees it and may e-stop it", file=sys.stderr)
    return publisher


@contextlib.contextmanager
def station_session(ctx: CliContext, bus: Bus, *, robot: str, estop: Callable[[str], None] | None,
                    recording: Callable[[], str], log: Callable[[str, str], None] | None = None,
                    ) -> Iterator[StationPublisher | None]:
    publisher = start_station(ctx, bus, robot=robot, estop=estop, recording=recording, log=log)
    try:
        yield publisher
    finally:
        if publisher is not None:
            publisher.stop()


# --------------------------------------------------------------------- commands
def run_station(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.cli.station_cmds import run_station as run

    return run(args, ctx)


# The lab room's commands: name, handler, help, description, options (flags, argparse keywords).
COMMANDS = (
    ("router", "run_router", "run the lab room's Zenoh router (the stations and the classroom connect to it)",
     "Runs a Zenoh router until Ctrl-C. The stations (`--station NAME --zenoh tcp/HOST:7447`) and the classroom "
     "(`classroom --zenoh tcp/HOST:7447`) connect to it. Give --zenoh-config FILE for its users' dictionary, "
     "access control and listen endpoints (docs/lab-room/router-acl.json5: one user/password a bench, a bench "
     "publishes only under its own name, only the classroom may e-stop; docs/lab-room/README.md).",
     (("--listen", {"metavar": "ENDPOINT",
                    "help": "where the router listens (default: the --zenoh-config file's listen.endpoints, "
                            f"else {DEFAULT_LISTEN}: every interface)"}),)),
    ("classroom", "run_classroom", "watch every station of the lab room; e-stop any of them",
     "One tile a station seen on the lab's network: its robot, state, e-stop, last error, recording and camera. "
     "Enter opens a station's panes read-only and live. The e-stop is the only remote command, and a station "
     "takes it only with the lab's secret (--zenoh-config).", ()),
    ("station", "run_station", "run this bench as a headless station until Ctrl-C (a lab room's demo: --demo hanoi)",
     "Keeps the arm connected and the session recorded until Ctrl-C; with --station NAME and --zenoh ENDPOINT "
     "the lab room's classroom sees it. --demo hanoi (simulator only) moves a 3-block tower between bases 1 and "
     "3 again and again; --demo idle holds the arm still. On the simulator its camera (--camera synthetic, the "
     "default; off for none) runs at the network's thumbnail rate.",
     (("--demo", {"choices": ("hanoi", "idle"), "default": "idle", "help": "what the arm does (default idle)"}),)),
)


def register(subparsers: argparse._SubParsersAction) -> None:
    for name, handler, help_text, description, options in COMMANDS:
        parser = add_command(subparsers, name, globals()[handler], help=help_text, description=description)
        for flag, keywords in options:
            parser.add_argument(flag, **keywords)


def run_router(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.network.lab_net import (
        NetError,
        NetOptions,
        check_endpoint,
        listen_endpoints,
        open_session,
        session_config,
    )

    config = getattr(args, "zenoh_config", None)
    try:
        endpoint = check_endpoint(args.listen) if args.listen is not None else None
        options = NetOptions(endpoint=endpoint, config_path=Path(config) if config else None)
        where = ", ".join(listen_endpoints(session_config(options, "router")))  # the ones Zenoh is given
        session = open_session(options, "router")
    except NetError as exc:
        raise CliError(f"router: {exc}") from None
    print(f"rhino-lab: the lab's router listens on {printable(where)} (Ctrl-C ends it)", file=sys.stderr, flush=True)
    stop = threading.Event()
    from app.cli.signals import SignalStop

    try:
        with SignalStop(stop.set):
            while not stop.wait(0.2):
                pass
    finally:
        session.close()
    return 0


def run_classroom(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.network.classroom import ClassroomWatcher
    from app.network.lab_net import NetError

    options = net_options(ctx, station=False)
    if options is None or not options.enabled:
        raise CliError("classroom: give the lab's router with --zenoh ENDPOINT (e.g. tcp/192.168.1.10:7447) "
                       "or --zenoh-config FILE")
    import socket

    watcher = ClassroomWatcher(options, sender=f"classroom on {socket.gethostname()}")
    try:
        watcher.start()
    except NetError as exc:
        raise CliError(f"classroom: {exc}") from None
    try:
        from app.classroom.run import run_classroom_loop

        run_classroom_loop(ctx, watcher)
    finally:
        watcher.close()
    return 0
