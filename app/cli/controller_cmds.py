"""`rhino-lab status|move|jog|grip|ungrip|home` on any port, and `rhino-lab sim --pty`.

Each action prints the controller's status after it; a refused or failed
action exits with status 2 and says why. Without `--port` the simulated
Rhino is the robot (a fresh one for each command: use `sim --pty` and
`--port TTY` for one that lives between commands).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING

from app.cli.context import CliContext, CliError
from rhino.config import JOINT_MOTORS, MOTOR_LETTERS, PROTOCOLS

if TYPE_CHECKING:
    from app.lab.session import LabSession


def add_global_options(parser: argparse.ArgumentParser) -> None:
    """--port, --protocol and --sim-clock, before the subcommand."""
    parser.add_argument(
        "--port",
        metavar="URL",
        help="the controller: a device (/dev/ttyUSB0), socket://, rfc2217://, rhinosim://; "
        "default: the simulated Rhino",
    )
    parser.add_argument(
        "--protocol", choices=PROTOCOLS, default=PROTOCOLS[0], help=f"the controller's protocol (default {PROTOCOLS[0]})"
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
    for letter in JOINT_MOTORS:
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
    p.add_argument("--pty", action="store_true", help="serve on a pseudo-terminal (the default, and for now the only way)")
    p.set_defaults(handler=run_sim)


def _act(ctx: CliContext, what: str, action: Callable[[LabSession], BaseException | None] | None) -> int:
    """Open the session (app/cli/lab_session.py), do `action` (one session command, waited for:
    its failure or None), print the controller's status; the session is recorded.

    SIGINT, SIGTERM and SIGHUP stop the arm and finish the recording (app.cli.signals).
    """
    from app.cli.lab_session import cli_session, port_url
    from app.cli.signals import Interrupted
    from app.lab.headless import wait_for
    from app.network.live import LiveControls
    from rhino.controller import Stopped
    from rhino.topics.bus import LOG
    from rhino.topics.messages import LogLine

    args = ctx.args
    url = port_url(args)
    with cli_session(ctx, ctx.config, command=what, source="cli", port_label=url,
                     # A Foxglove client's e-stop stops the action as a signal does; no target point (one action only).
                     controls=lambda lab: LiveControls(estop=lab.stop_runs),
                     failed=lambda exc: str(exc) + _protocol_hint(exc, args.protocol)) as opened:
        lab, watch = opened.lab, opened.watch
        bus = lab.bus
        if watch.signum is not None:
            return _signalled(ctx, bus, what, watch.signum, "before anything moved")
        if action is not None:
            try:
                failure = action(lab)
            except Interrupted as exc:
                lab.stop_runs()
                return _signalled(ctx, bus, what, exc.signum, "a stop was sent; the arm may not have halted")
            if failure is not None:
                if watch.signum is not None:
                    how = "every motor halted where it was" if isinstance(failure, Stopped) else str(failure)
                    return _signalled(ctx, bus, what, watch.signum, f"stopped the arm ({how})")
                bus.publish(LOG, LogLine(f"{what}: {failure}", "error"))
                raise CliError(f"{what}: {failure}")
            if watch.signum is not None:
                return _signalled(ctx, bus, what, watch.signum, "it had finished; the arm is still")
        read: list = []  # the status read on the service's thread, after the action, as any action
        failure = wait_for(lab.robot.service.submit("status", lambda controller: read.append(controller.status())))
        if failure is not None:
            raise CliError(f"status: {failure}{_protocol_hint(failure, args.protocol)}")
        status = read[0]
        bus.publish(LOG, LogLine(f"{what}: done"))
        if watch.signum is not None:  # it came during the status read: the action was done
            return _signalled(ctx, bus, what, watch.signum, "it had finished; the arm is still")
        reports_counts = lab.robot.controller.reports_counts
    payload = status.to_json()
    payload["counts_source"] = "controller" if reports_counts else "host"
    text = _status_text(status, what)
    if not reports_counts:
        text += "\n" + HOST_COUNTS_NOTE
    return ctx.emit(payload, text)


def _jogged(lab: LabSession, motor: str, counts: int) -> BaseException | None:
    """The session's jog (cut at the joint limit, as for every caller; what cut it is said),
    waited for: its failure or None."""
    from app.cli.signals import say
    from app.lab.headless import WAIT_STEP_S

    note = lab.jog(motor, counts)
    if note:
        say(note)
    while not lab.wait_jogs(WAIT_STEP_S):
        pass
    return lab.robot.jog_error


def _signalled(ctx: CliContext, bus, what: str, signum: int, outcome: str) -> int:
    """Say which signal ended `what` and how the arm was left; 128 + signo."""
    from app.cli.signals import exit_status, say, signal_name
    from rhino.topics.bus import LOG
    from rhino.topics.messages import LogLine

    message = f"{what}: {signal_name(signum)}: {outcome}"
    bus.publish(LOG, LogLine(message, "error"))
    if ctx.json:
        ctx.fail(message)
    else:
        say(message)
    return exit_status(signum)


def _protocol_hint(exc: Exception, protocol: str) -> str:
    """Answers that make no sense often mean the other controller: say how to pick it."""
    from rhino.controller import ProtocolError, Timeout

    if not isinstance(exc, ProtocolError | Timeout):
        return ""
    other = "mark4" if protocol == "mark3" else "mark3"
    name = {"mark3": "Mark III", "mark4": "Mark IV"}[other]
    return f" (if the controller is a {name}, say --protocol {other})"


HOST_COUNTS_NOTE = (
    "note      a Mark III reports no positions: these counts are the host's, kept by this command "
    "since it connected (at 0 then, wherever the arm was); home first, or use one session (the app)"
)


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
    from app.lab.headless import wait_for

    targets = {m: getattr(args, m) for m in JOINT_MOTORS}
    return _act(ctx, "move", lambda lab: wait_for(lab.move_to_counts(targets)))


def run_jog(args: argparse.Namespace, ctx: CliContext) -> int:
    motor = args.MOTOR.upper()
    if motor not in MOTOR_LETTERS:
        raise CliError(f'jog: unknown motor "{args.MOTOR}": expected one of A, B, C, D, E, F')
    return _act(ctx, f"jog {motor} {args.N:+d}", lambda lab: _jogged(lab, motor, args.N))


def run_grip(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.lab.headless import wait_for

    return _act(ctx, "grip", lambda lab: wait_for(lab.grip()))


def run_ungrip(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.lab.headless import wait_for

    return _act(ctx, "ungrip", lambda lab: wait_for(lab.ungrip()))


def run_home(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.lab.headless import wait_for

    if args.hard:
        return _act(ctx, "hard home", lambda lab: wait_for(lab.hard_home()))
    return _act(ctx, "soft home", lambda lab: wait_for(lab.soft_home()))


def run_sim(args: argparse.Namespace, ctx: CliContext) -> int:
    if sys.platform == "win32":
        raise CliError("sim --pty: pseudo-terminals need a POSIX system")
    from rhino.sim import create_simulator
    from rhino.sim.pty_server import PtyServer

    protocol = args.protocol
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
