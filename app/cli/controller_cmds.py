"""`rhino-lab status|move|jog|grip|ungrip|home` on any port, and `rhino-lab sim --pty`.

Each action prints the controller's status after it; a refused or failed
action exits with status 2 and says why. Without `--port` the simulated
Rhino is the robot (a fresh one for each command: use `sim --pty` and
`--port TTY` for one that lives between commands).
"""

from __future__ import annotations

import argparse
import sys

from app.cli.context import CliContext, CliError
from rhino.config import MOTOR_LETTERS
from rhino.errors import RhinoError


def add_global_options(parser: argparse.ArgumentParser) -> None:
    """--port, --protocol and --sim-clock, before the subcommand."""
    parser.add_argument(
        "--port",
        metavar="URL",
        help="the controller: a device (/dev/ttyUSB0), socket://, rfc2217://, rhinosim://; "
        "default: the simulated Rhino",
    )
    parser.add_argument(
        "--protocol", choices=("mark3", "mark4"), default="mark3", help="the controller's protocol (default mark3)"
    )
    parser.add_argument(
        "--sim-clock",
        choices=("real", "fast"),
        default="real",
        help="the simulator's clock: real time (default) or fast (virtual, as fast as it can)",
    )


def register(subparsers: argparse._SubParsersAction) -> None:
    def json_flag(p: argparse.ArgumentParser) -> None:
        p.add_argument("--json", action="store_true", help="print one JSON object")

    p = subparsers.add_parser("status", help="the controller's counts, moving and stalled motors, switches")
    json_flag(p)
    p.set_defaults(handler=run_status)

    p = subparsers.add_parser("move", help="move motors B..F to absolute counts")
    for letter in ("B", "C", "D", "E", "F"):
        p.add_argument(letter, type=int, help=f"motor {letter} target (counts)")
    json_flag(p)
    p.set_defaults(handler=run_move)

    p = subparsers.add_parser("jog", help="move one motor by N counts")
    p.add_argument("MOTOR", help="A..F")
    p.add_argument("N", type=int, help="counts (signed)")
    json_flag(p)
    p.set_defaults(handler=run_jog)

    for name, text in (("grip", "close the gripper"), ("ungrip", "open the gripper")):
        p = subparsers.add_parser(name, help=text)
        json_flag(p)
        p.set_defaults(handler=run_grip if name == "grip" else run_ungrip)

    p = subparsers.add_parser("home", help="hard home (limit switches, zero counts) or soft home (counts to 0)")
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--hard", action="store_true", help="find the limit switches and zero the counts")
    which.add_argument("--soft", action="store_true", help="move every motor to 0 counts")
    json_flag(p)
    p.set_defaults(handler=run_home)

    p = subparsers.add_parser(
        "sim",
        help="serve the simulated Rhino on a pseudo-terminal",
        description="Prints the tty path on its first line and serves until interrupted (Ctrl-C).",
    )
    p.add_argument("--protocol", dest="sim_protocol", choices=("mark3", "mark4"), help="default: the global --protocol")
    p.add_argument("--pty", action="store_true", help="serve on a pseudo-terminal (the only way for now)")
    p.set_defaults(handler=run_sim)


def _port_url(args: argparse.Namespace) -> str:
    from app.settings import robot_url

    return robot_url(args.port, args.sim_clock)


def _act(ctx: CliContext, what: str, action) -> int:
    """Open the controller, do `action`, print the status; the session is recorded."""
    from app.cli.recording_cmds import record_session
    from rhino.bus import COMMAND, ENCODERS, LOG, Bus
    from rhino.controller import open_controller
    from rhino.messages import ControllerCommand, EncoderState, LogLine

    args = ctx.args
    url = _port_url(args)
    bus = Bus()
    with record_session(ctx, bus, protocol=args.protocol, port=url, command=what):
        try:
            controller = open_controller(url, args.protocol, ctx.config)
        except RhinoError as exc:
            bus.publish(LOG, LogLine(f"cannot open {url}: {exc}", "error"))
            raise CliError(str(exc) + _protocol_hint(exc, args.protocol)) from None

        def on_exchange(command: bytes, reply: bytes) -> None:
            bus.publish(COMMAND, ControllerCommand.from_exchange(command, reply, "cli", args.protocol))

        controller.line.on_exchange = on_exchange
        try:
            if action is not None:
                try:
                    action(controller)
                except RhinoError as exc:
                    bus.publish(LOG, LogLine(f"{what}: {exc}", "error"))
                    raise CliError(f"{what}: {exc}") from None
            try:
                status = controller.status()
            except RhinoError as exc:
                raise CliError(f"status: {exc}{_protocol_hint(exc, args.protocol)}") from None
            bus.publish(ENCODERS, EncoderState.from_status(status, MOTOR_LETTERS))
            bus.publish(LOG, LogLine(f"{what}: done"))
        finally:
            controller.close()
    return ctx.emit(status.to_json(), _status_text(status, what))


def _protocol_hint(exc: Exception, protocol: str) -> str:
    """Answers that make no sense often mean the other controller: say how to pick it."""
    from rhino.controller import ProtocolError, Timeout

    if not isinstance(exc, ProtocolError | Timeout):
        return ""
    other = "mark4" if protocol == "mark3" else "mark3"
    name = {"mark3": "Mark III", "mark4": "Mark IV"}[other]
    return f" (if the controller is a {name}, say --protocol {other})"


def _status_text(status, what: str) -> str:
    def letters(items) -> str:
        return " ".join(items) if items else "none"

    closed = [m for m in MOTOR_LETTERS if status.limit_switches.get(m)]
    lines = [
        f"{what}: done" if what != "status" else "status",
        "counts    " + "  ".join(f"{m}={status.counts[m]}" for m in MOTOR_LETTERS),
        f"moving    {letters(status.moving)}",
        f"stalled   {letters(status.stalled)}",
        f"switches  closed: {letters(closed)}",
        f"error     {status.error or 'none'}",
    ]
    return "\n".join(lines)


def run_status(args: argparse.Namespace, ctx: CliContext) -> int:
    return _act(ctx, "status", None)


def run_move(args: argparse.Namespace, ctx: CliContext) -> int:
    targets = {m: getattr(args, m) for m in ("B", "C", "D", "E", "F")}
    return _act(ctx, "move", lambda c: c.move_to(targets))


def run_jog(args: argparse.Namespace, ctx: CliContext) -> int:
    motor = args.MOTOR.upper()
    if motor not in MOTOR_LETTERS:
        raise CliError(f'jog: unknown motor "{args.MOTOR}": expected one of A, B, C, D, E, F')
    return _act(ctx, f"jog {motor} {args.N:+d}", lambda c: c.jog(motor, args.N))


def run_grip(args: argparse.Namespace, ctx: CliContext) -> int:
    return _act(ctx, "grip", lambda c: c.grip())


def run_ungrip(args: argparse.Namespace, ctx: CliContext) -> int:
    return _act(ctx, "ungrip", lambda c: c.ungrip())


def run_home(args: argparse.Namespace, ctx: CliContext) -> int:
    if args.hard:
        return _act(ctx, "hard home", lambda c: c.hard_home())
    return _act(ctx, "soft home", lambda c: c.soft_home())


def run_sim(args: argparse.Namespace, ctx: CliContext) -> int:
    if not args.pty:
        raise CliError("sim: say --pty (the simulator is served on a pseudo-terminal)")
    if sys.platform == "win32":
        raise CliError("sim --pty: pseudo-terminals need a POSIX system")
    from rhino.sim import create_simulator
    from rhino.sim.pty_server import PtyServer

    protocol = args.sim_protocol or args.protocol
    server = PtyServer(create_simulator(ctx.config, name="pty", clock=args.sim_clock), protocol)
    print(server.path, flush=True)
    print(
        f"serving a simulated Rhino ({protocol}, {args.sim_clock} clock) on {server.path}; Ctrl-C stops",
        file=sys.stderr,
        flush=True,
    )
    import signal

    def finish(signum, frame) -> None:
        server.stop_event.set()

    # Explicit handlers: a background job may have inherited SIGINT ignored.
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, finish)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    return 0
