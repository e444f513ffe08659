"""`rhino-lab replay FILE --reenact`: the recorded controller commands sent again, and what differs.

By default to a fresh simulator on its virtual clock (no waiting), set up as
the recording's first `/sim/world` shows the table (the tower's base, its
blocks, the single blocks) with the recorded robot config (`robot.toml` in
the file; `--robot` overrides it). Then the re-enacted world is compared
with each recorded `/sim/world` (rhino/tasks/reenact.py). Exit 0 when the
world at the end matches within the tolerances, 2 when it differs (the report
on stdout, one line on stderr saying what differs).

A real robot only with an explicit `--port` and a confirmation (`--yes` for
scripts): the arm moves as it moved in the recording, at its recorded pace.
A robot has no ground truth: the run passes when every command went; a
signal stops the arm and exits 128 + its number.
"""

from __future__ import annotations

import argparse
import bisect
import sys
import threading
from dataclasses import replace
from pathlib import Path

from app.cli.context import CliContext, CliError, printable
from app.cli.recording_files import open_recording, replay_refusal
from rhino.numbers import duration_text

# A re-enactment that differs is a failed check: the CLI contract's status 2, its report on stdout.
EXIT_DIFFERS = 2


def add_arguments(replay: argparse.ArgumentParser) -> None:
    replay.add_argument("--reenact", action="store_true",
                        help="send the recorded controller commands, with their timing, to a fresh simulator "
                        "and report where its world differs from the recorded one (exit 0 if it matches)")
    replay.add_argument("--yes", action="store_true",
                        help="with --reenact --port: do not ask before moving the robot (for scripts)")
    replay.add_argument("--tolerance-cm", type=float, default=0.5, metavar="CM",
                        help="with --reenact: how far a block may be from its recorded place (default 0.5)")
    replay.add_argument("--tolerance-deg", type=float, default=1.0, metavar="DEG",
                        help="with --reenact: how far a joint may be from its recorded angle (default 1)")
    replay.add_argument("--json", action="store_true", help="with --reenact: print one JSON object")


def _recorded(rec, path: str):
    """(commands, worlds, protocol, robot.toml text or None) of the recording."""
    from recordings.codec import DecodeError, decode
    from rhino.tasks.reenact import RecordedCommand, RecordedWorld
    from rhino.topics.bus import COMMAND, SIM_WORLD

    if not rec.summary.topics.get(COMMAND) or not rec.summary.topics[COMMAND].count:
        raise CliError(f"{path}: holds no {COMMAND} messages: nothing to re-enact "
                       f"(its topics: {', '.join(rec.summary.topics) or 'none'})")
    raw_commands, raw_worlds = [], []
    try:
        for m in rec.iter_messages([COMMAND, SIM_WORLD]):
            if m.topic == COMMAND:
                raw_commands.append((m.log_time_ns, decode(m.schema_name, m.data)))
            elif m.topic == SIM_WORLD:
                raw_worlds.append((m.log_time_ns, decode(m.schema_name, m.data)))
    except DecodeError as exc:
        raise CliError(f"{path}: {exc}; nothing was sent") from None
    if rec.damage:
        raise CliError(f"{path}: {'; '.join(rec.damage)}; nothing was sent")
    t0 = raw_commands[0][0]
    times = [t for t, _ in raw_commands]
    commands = [RecordedCommand(t - t0, c.text, c.reply) for t, c in raw_commands]
    worlds = [RecordedWorld(bisect.bisect_right(times, t) - 1, max(0, t - t0), w) for t, w in raw_worlds]
    protocol = next((c.protocol for _, c in raw_commands if c.protocol), "")
    toml = next((a.data for a in rec.attachments() if a.name == "robot.toml"), None)
    return commands, worlds, protocol, toml


def _config(ctx: CliContext, toml: bytes | None):
    from rhino.config.robot import parse_config
    from rhino.errors import RhinoError

    if ctx.args.robot or toml is None:
        return ctx.config
    try:
        return parse_config(toml.decode("utf-8"), "robot.toml (in the recording)")
    except (RhinoError, UnicodeDecodeError) as exc:
        raise CliError(f"the recording's robot.toml does not load ({exc}); give --robot FILE") from None


def _confirm(ctx: CliContext, port: str, protocol: str, n_commands: int, duration_s: float) -> None:
    if ctx.args.yes:
        return
    question = (f"re-enact: send {n_commands} recorded {protocol} commands ({duration_text(duration_s, 1)}) to the robot "
                f"on {port}? "
                "It will move as it moved in the recording. Type yes to go on: ")
    if not sys.stdin.isatty():
        raise CliError(f"re-enact: --port {port} moves a robot: run it at a terminal to confirm, "
                       "or add --yes; nothing was sent")
    try:
        answer = input(question)
    except EOFError:
        answer = ""
    if answer.strip().lower() not in ("y", "yes"):
        raise CliError("re-enact: not confirmed; nothing was sent")


def run_reenact(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.cli.signals import SignalStop, exit_status
    from rhino.controller import controller_class, open_port
    from rhino.errors import RhinoError
    from rhino.sim import create_simulator, forget_simulator
    from rhino.sim.clock import RealClock
    from rhino.tasks.reenact import Reenactor, Tolerances, on_fast_clock, report_lines, scene_for

    for name in ("tolerance_cm", "tolerance_deg"):
        value = getattr(args, name)
        if not (value >= 0 and value < float("inf")):
            raise CliError(f"replay: --{name.replace('_', '-')} {value:g}: expected a number 0 or more")
    with open_recording(args.FILE) as rec:
        refusal = replay_refusal(args.FILE, rec.summary)
        if refusal:
            raise CliError(refusal)
        commands, worlds, protocol, toml = _recorded(rec, args.FILE)
    protocol = protocol or args.protocol
    config = _config(ctx, toml)
    robot_port = args.port if args.port and not args.port.startswith("rhinosim://") else None
    sim = None
    if robot_port is None:
        if worlds:
            config = replace(config, scene=scene_for(worlds[0].world, config.scene))
        sim = create_simulator(config, clock="fast")
        url = sim.url(protocol)
    else:
        _confirm(ctx, robot_port, protocol, len(commands), commands[-1].offset_ns / 1e9)
        url = robot_port
    stop = threading.Event()
    try:
        try:
            controller = controller_class(protocol)(open_port(url, protocol, config), config)
        except RhinoError as exc:
            raise CliError(f"re-enact: {exc}; nothing was sent") from None
        truth = None
        if sim is not None:
            from rhino.topics.messages import SimWorld

            def truth():
                return SimWorld.from_truth(sim.ground_truth())

        reenactor = Reenactor(controller.line, sim.clock if sim is not None else RealClock(), protocol, truth,
                              config.scene, Tolerances(args.tolerance_cm, args.tolerance_deg), stop_event=stop)
        watch = SignalStop(stop.set)
        finished = False
        try:
            paced = not (sim is not None and on_fast_clock(commands, protocol, controller.line.char_s))
            with watch:
                report = reenactor.run(commands, worlds, paced)
            finished = not stop.is_set()
        except RhinoError as exc:
            raise CliError(f"re-enact: {exc}") from None
        finally:
            if robot_port is not None and not finished:
                try:
                    controller.stop()  # cut short (a signal, a lost line): the arm must not run on
                except RhinoError:
                    pass
            controller.close()
    finally:
        if sim is not None:
            forget_simulator(sim.name)
    where = f"the robot on {robot_port}" if robot_port else "a fresh simulator"
    lines = [f"re-enacted {Path(args.FILE).name} ({protocol}) on {where}", *report_lines(report)]
    if robot_port is not None:
        lines.append("a robot has no ground truth: no world was compared (replies differ with timing)")
    elif not worlds:
        lines.append("the recording has no /sim/world (a robot's session?): there was no world to compare")
    payload = {
        "file": args.FILE, "protocol": protocol, "target": robot_port or "simulator",
        "matches": report.matches if robot_port is None else not report.stopped,
        "commands_sent": report.commands_sent, "replies_differed": report.replies_differed,
        "worlds_checked": report.worlds_checked, "worlds_differed": report.worlds_differed,
        "differences": [{"time_s": d.offset_ns / 1e9, "what": d.text} for d in report.differences],
        "final_differences": list(report.final_differences), "start_differences": list(report.start_differences),
        "recorded_towers": report.recorded_towers, "reenacted_towers": report.reenacted_towers,
        "stopped": report.stopped,
    }
    if watch.signum is not None:
        payload["error"] = f"re-enact: {watch.name}: {report.stopped}"
    elif not payload["matches"]:
        what = "; ".join(report.final_differences) or report.stopped or "the towers differ"
        payload["error"] = f"re-enact: the re-enacted world differs from the recorded one: {what}"
    ctx.emit(payload, "\n".join(lines))
    if "error" in payload and not ctx.json:
        print(f"rhino-lab: {printable(payload['error'])}", file=sys.stderr)
    if watch.signum is not None:
        return exit_status(watch.signum)
    return 0 if payload["matches"] else EXIT_DIFFERS
