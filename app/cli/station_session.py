"""`--station NAME` on the app and every robot command: the lab room's options (`--zenoh ENDPOINT`,
`--zenoh-config FILE`, `--station-camera-hz HZ`) checked before anything is opened, recorded or
moved, and the station published for as long as the command (or the app) runs.

The lab room's own commands (`router`, `classroom`, `station`) are app/cli/lab_cmds.py; what
crosses the network is app/network/station.py's.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

from app.cli.context import CliContext, CliError, number_in_range, printable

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
