"""A lab room on Zenoh (issue 17): the commands `router`, `classroom` and `station`.

A station (`--station NAME` with `--zenoh ENDPOINT` or `--zenoh-config FILE` on
the app and every robot command, app/cli/station_session.py) publishes its
session's bus under `rhino/<station>/...` for as long as the command (or the
app) runs; see app/network/station.py for what crosses the network and
docs/ARCHITECTURE.md ("A lab room") for the key layout and how to run the router.
"""

from __future__ import annotations

import argparse
import sys
import threading
from pathlib import Path

from app.cli.context import CliContext, CliError, add_command, printable
from app.cli.station_session import net_options
from app.network.lab_net import DEFAULT_LISTEN  # plain Python: zenoh is imported only by a session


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
        from app.cli.app_cmd import settings_from_args
        from app.main import make_app

        run_classroom_loop(watcher, lambda station: make_app(ctx.config, settings_from_args(ctx), remote=station))
    finally:
        watcher.close()
    return 0
