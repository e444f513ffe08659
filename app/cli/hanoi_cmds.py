"""`rhino-lab hanoi --from A --to B [--blocks N] [--bases FILE] [--json]`: lab 2, headless.

Without `--port` a fresh simulated Rhino is the robot, with the tower of N
blocks standing at the start base; its tower bases are the scene's, computed
through IK. On a real robot give `--bases FILE` (bases taught with the pendant,
or world coordinates). Exits 0 only when the tower stands at the destination
(on the simulator: as its world shows it; on a robot: every move was made).
The session is recorded like the other robot commands; Ctrl-C, SIGTERM or
SIGHUP stops the arm, finishes the recording and exits 128 + the signal number.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

from app.cli.context import CliContext, CliError, printable
from rhino.errors import RhinoError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "hanoi",
        help="move a Tower of Hanoi from one base to another (lab 2)",
        description="Moves the tower of blocks (1 on top) from base --from to base --to, obeying lab 2's "
        "rules. On the simulator (the default) it needs no set-up.",
    )
    p.add_argument("--from", dest="start", type=int, required=True, metavar="BASE", help="start base: 1, 2 or 3")
    p.add_argument("--to", dest="destination", type=int, required=True, metavar="BASE",
                   help="destination base: 1, 2 or 3 (not the start)")
    p.add_argument("--blocks", type=int, default=3, metavar="N", help="how many blocks (default 3)")
    p.add_argument("--bases", metavar="FILE",
                   help="tower bases (TOML: taught counts or world x, y); default: the simulator's scene")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=run_hanoi)


def _payload(state, truth, scene) -> dict:
    from rhino.tasks.hanoi import towers_from_blocks

    if truth is not None:
        towers, _ = towers_from_blocks(truth.blocks, scene.tower_bases_world_cm, scene.base_tolerance_cm)
        violations = [v.message for v in truth.violations]
    else:
        towers, violations = state.towers, []
    return {"moves": state.moves_done, "violations": violations, "final_towers": [list(t) for t in towers]}


def _wait_interruptibly(runner):
    """The runner's final state. Waited for in short steps: a signal the kernel hands to
    another thread runs its Python handler only when the main thread wakes."""
    from app.lab.headless import WAIT_STEP_S

    while not (state := runner.wait(timeout=WAIT_STEP_S)).finished:
        pass
    return state


def run_hanoi(args: argparse.Namespace, ctx: CliContext) -> int:
    from rhino.tasks.hanoi import check_request

    # Refused before the session, simulator and recorder are imported (a second of start-up).
    try:
        check_request(args.blocks, args.start, args.destination)
    except RhinoError as exc:
        raise CliError(f"hanoi: {exc}") from None
    from app.cli.lab_session import cli_session, port_url
    from app.cli.signals import Interrupted, exit_status, say
    from app.lab.session import HanoiChanged
    from rhino.tasks.hanoi_bases import default_bases, load_bases, resolve_positions

    config = ctx.config
    if args.port is None:
        # A fresh simulator whose tower stands where this run starts.
        scene = replace(config.scene, tower_start_base=args.start, tower_block_count=args.blocks)
        config = replace(config, scene=scene)
    elif not args.port.startswith("rhinosim://") and args.bases is None:
        raise CliError("hanoi: on a real robot give --bases FILE (tower bases taught with the pendant, or their "
                       "world x, y); the default bases are the simulator's scene")
    else:
        port_url(args)  # a bad --port is refused before anything is opened
    try:
        bases = load_bases(args.bases) if args.bases else default_bases(config.scene)
        positions = resolve_positions(bases, config, args.blocks)
    except RhinoError as exc:
        raise CliError(f"hanoi: {exc}; nothing was moved") from None

    def on_event(event: object) -> None:
        if not isinstance(event, HanoiChanged) or ctx.json:
            return
        state = event.state
        if state.state == "running" and state.phase in ("start", "approach", "soft home"):
            try:
                print(f"hanoi: {printable(state.message)}", file=sys.stderr, flush=True)
            except (OSError, ValueError):  # the terminal went away (SIGHUP): the run stops on its own
                pass

    command = f"hanoi --from {args.start} --to {args.destination} --blocks {args.blocks}"
    with cli_session(ctx, config, command=command, source="hanoi", busy="the Tower of Hanoi",
                     failed=lambda exc: f"hanoi: {exc}; nothing was moved") as opened:
        lab, watch = opened.lab, opened.watch
        lab.listen(on_event)
        if watch.signum is None:
            # Listed as the app lists a run: a replay's (and a watching classroom's) Hanoi pane shows it.
            runner = lab.run_hanoi(positions, args.blocks, args.start, args.destination)
            try:
                state = _wait_interruptibly(runner)
            except Interrupted:
                runner.stop()
                state = runner.wait(timeout=10)
        else:
            runner = lab.prepare_hanoi(positions, args.blocks, args.start, args.destination)
            state = runner.state
        truth = opened.simulator.ground_truth() if opened.simulator is not None else None
    payload = _payload(state, truth, config.scene)
    if watch.signum is not None and state.state != "done":
        # A finished run sends nothing more, and its motion was halted by the stop.
        how = {"idle": "before anything moved", "running": "the arm may still be moving",
               "paused": "the arm may still be moving"}.get(state.state, "stopped the arm")
        payload["error"] = f"hanoi: {watch.name}: {how} ({state.message})"
        if ctx.json:
            ctx.emit(payload, "")
        else:
            say(payload["error"])
        return exit_status(watch.signum)
    if state.state != "done":
        payload["error"] = state.message
        if ctx.json:
            ctx.emit(payload, "")
        else:
            print(f"rhino-lab: hanoi: {printable(state.message)}", file=sys.stderr)
        return 130 if state.state == "stopped" else 2
    text = "\n".join([
        state.message,
        *(f"base {i}: {' '.join(map(str, t)) or '(empty)'}" for i, t in enumerate(payload["final_towers"], 1)),
        "(each tower bottom to top; block 1 was the top of the starting tower)",
    ])
    return ctx.emit(payload, text)
