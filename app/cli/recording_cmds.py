"""`rhino-lab info|cat|recover FILE`, and session recording for robot commands.

`info` prints what `mcap info` does (duration, topics with counts and
schemas, compression, chunks); `cat` prints messages as JSON lines in
log-time order; `recover` turns an unfinished recording into an indexed
file. All three work on any MCAP file. `record_session` is what a command
that talks to a robot wraps itself in: it honours `--record-dir` and
`--no-record` and prints the path on exit.
"""

from __future__ import annotations

import argparse
import base64
import contextlib
import json
import sys
from collections.abc import Iterator, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

from app.cli.context import CliContext, CliError, printable
from rhino.numbers import duration_text

if TYPE_CHECKING:
    from app.network.live import LiveControls
    from recordings.reader import RawMessage, Recording, RecordingSummary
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


def register(subparsers: argparse._SubParsersAction) -> None:
    info = subparsers.add_parser(
        "info",
        help="summarise a recording (any MCAP file)",
        description="Recordings go to --record-dir DIR, by default the user data folder "
        "(platformdirs), e.g. ~/.local/share/rhino-lab/recordings on Linux.",
    )
    info.add_argument("FILE")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(handler=run_info)

    cat = subparsers.add_parser(
        "cat", help="print a recording's messages as JSON lines",
        description="One JSON object a line: topic, times, schema and the message's data. A number the "
        "file holds as NaN or Infinity (no JSON number) is printed as null, and stderr says how many.",
    )
    cat.add_argument("FILE")
    cat.add_argument(
        "--topic", action="append", metavar="T", help="only this topic (may be given more than once)"
    )
    cat.set_defaults(handler=run_cat)

    recover = subparsers.add_parser("recover", help="make an unfinished recording whole again")
    recover.add_argument("FILE")
    recover.add_argument(
        "-o", "--output", metavar="OUT",
        help="where to write (default: a free name beside FILE); never an existing file without --force",
    )
    recover.add_argument("--force", action="store_true", help="overwrite OUT if it exists (never FILE itself)")
    recover.add_argument("--json", action="store_true", help="print one JSON object")
    recover.set_defaults(handler=run_recover)

    replay = subparsers.add_parser(
        "replay",
        help="open the app on a recorded session instead of a robot",
        description="Replays FILE in the app with its recorded timing: the views show what the "
        "robot did. Keys: ctrl+t play/pause, < > slower/faster (0.1x-10x), ctrl+left/right "
        "5 s back/forward, ctrl+n one message. Nothing is sent to a robot. With --reenact, no app: "
        "the recorded controller commands go, with their timing, to a fresh simulator (or, with "
        "--port and a confirmation, a robot), and the re-enacted world is compared with the recorded one.",
    )
    replay.add_argument("FILE", help="an MCAP recording (rhino-lab's, or any with its topics)")
    from app.cli.reenact_cmd import add_arguments

    add_arguments(replay)
    replay.set_defaults(handler=run_replay)


# ---------------------------------------------------------------- recording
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
    from app.cli.lab_cmds import check_station_options, start_station
    from app.cli.live_cmds import start_live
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


# --------------------------------------------------------------------- info
def _open(path: str) -> Recording:
    from recordings.errors import RecordingError
    from recordings.reader import Recording

    try:
        return Recording.open(path)
    except RecordingError as exc:
        raise CliError(str(exc)) from None


def _time_text(ns: int) -> str:
    when = datetime.fromtimestamp(ns / 1e9, tz=UTC)
    return f"{when.isoformat(timespec='milliseconds')} ({ns / 1e9:.9f})"


def info_payload(s: RecordingSummary) -> dict:
    return {
        "duration_s": s.duration_s,
        "message_count": s.message_count,
        "topics": {t: {"count": ts.count, "schema": ts.schema_name} for t, ts in s.topics.items()},
        "chunk_count": s.chunk_count,
        "compression": s.compression,
        "finished": s.finished,
        "problem": s.problem,
    }


def attachment_rows(rec: Recording) -> list[dict]:
    """Name, media type and size of each attachment (robot.toml, robot.urdf), in file order."""
    return [{"name": a.name, "media_type": a.media_type, "size_bytes": len(a.data)} for a in rec.attachments()]


def info_text(path: str, s: RecordingSummary, live: bool = False, attachments: Sequence[dict] = ()) -> str:
    lines = [
        f"file:        {path}",
        f"library:     {s.library or '(none)'}",
        f"messages:    {s.message_count}",
        f"duration:    {s.duration_s:.3f} s ({duration_text(s.duration_s, 3)})",
    ]
    if s.message_count:
        lines += [f"start:       {_time_text(s.start_ns)}", f"end:         {_time_text(s.end_ns)}"]
    comp = ", ".join(f"{name}: {n}" for name, n in sorted(s.compression.items())) or "no chunks"
    lines += [f"compression: {comp}", f"chunks:      {s.chunk_count}", f"topics:      {len(s.topics)}"]
    if s.topics:
        width = max(len(t) for t in s.topics)
        count_width = max(len(str(ts.count)) for ts in s.topics.values())
        for topic, ts in s.topics.items():
            schema = ts.schema_name or "(no schema)"
            rate = f"({ts.count / s.duration_s:.2f} Hz)" if s.duration_s > 0 and ts.count > 1 else ""
            lines.append(
                f"  {topic:<{width}}  {ts.count:>{count_width}} msgs {rate:>12}  {schema}  [{ts.message_encoding}]"
            )
    lines.append(f"attachments: {s.attachment_count}")
    if attachments:
        from rhino.files import format_bytes

        width = max(len(a["name"]) for a in attachments)
        lines += [f"  {a['name']:<{width}}  {a['media_type']}  {format_bytes(a['size_bytes'])}" for a in attachments]
    lines.append(f"metadata:    {s.metadata_count}")
    if live:
        lines.append("state:       being recorded by a running session (this is what is on disk so far)")
    elif s.finished:
        lines.append("state:       finished" + (", indexed" if s.indexed else ", no index (read by a scan)"))
    else:
        why = s.problem or "no footer"
        lines.append(f"state:       unfinished ({why}); `rhino-lab recover {path}` makes it whole")
    return "\n".join(lines)


def run_info(args: argparse.Namespace, ctx: CliContext) -> int:
    from recordings.recorder import is_being_recorded

    with _open(args.FILE) as rec:
        live = is_being_recorded(args.FILE)
        attachments = attachment_rows(rec)
        return ctx.emit({**info_payload(rec.summary), "attachments": attachments, "being_recorded": live},
                        info_text(args.FILE, rec.summary, live, attachments))


# ---------------------------------------------------------------------- cat
def message_json(m: RawMessage, not_finite: list[int] | None = None) -> dict:
    """One `cat` line; a NaN or Infinity in the message is printed as null (and counted in
    `not_finite[0]`): JSON has no such numbers."""
    from recordings.finite_json import loads_finite

    out = {"topic": m.topic, "log_time_ns": m.log_time_ns, "publish_time_ns": m.publish_time_ns,
           "sequence": m.sequence, "schema": m.schema_name}
    if m.message_encoding == "json":
        try:
            out["data"], bad = loads_finite(m.data)
            if not_finite is not None:
                not_finite[0] += bad
            return out
        except ValueError:
            pass
    out["encoding"] = m.message_encoding
    out["data_base64"] = base64.b64encode(m.data).decode("ascii")
    return out


def run_cat(args: argparse.Namespace, ctx: CliContext) -> int:
    from recordings.errors import RecordingError
    from recordings.recorder import is_being_recorded

    with _open(args.FILE) as rec:
        if args.topic:
            unknown = sorted(set(args.topic) - set(rec.summary.topics))
            if unknown:
                raise CliError(f"{args.FILE}: no topic {', '.join(unknown)}; it has {', '.join(rec.summary.topics)}")
        not_finite = [0]
        try:
            for m in rec.iter_messages(args.topic):
                sys.stdout.write(json.dumps(message_json(m, not_finite), separators=(",", ":"),
                                            allow_nan=False) + "\n")
        except RecordingError as exc:
            sys.stdout.flush()
            raise CliError(f"stopped: {exc}") from None
        except BrokenPipeError:  # `rhino-lab cat f | head`
            with contextlib.suppress(OSError):
                sys.stdout.close()
            return 0
        if not_finite[0]:
            print(f"rhino-lab: {args.FILE}: {not_finite[0]} numbers that were not finite (NaN or Infinity) "
                  "were printed as null", file=sys.stderr)
        if rec.damage:
            raise CliError(f"{args.FILE}: {'; '.join(rec.damage)}; every other message was printed")
        if is_being_recorded(args.FILE):
            print(f"rhino-lab: {printable(args.FILE)}: a running session is still recording it; "
                  "these are the messages on disk so far", file=sys.stderr)
        elif rec.summary.problem:
            print(f"rhino-lab: {printable(args.FILE)}: the rest is unreadable: {printable(rec.summary.problem)}",
                  file=sys.stderr)
    return 0


# ------------------------------------------------------------------ recover
def run_recover(args: argparse.Namespace, ctx: CliContext) -> int:
    from recordings.errors import RecordingError
    from recordings.paths import open_recording_file
    from recordings.recovery import is_finished, recover_file

    source = Path(args.FILE)
    try:
        open_recording_file(source).close()  # a FIFO or a device is refused before anything reads it
        if is_finished(source):
            return ctx.emit({"recovered": False, "file": str(source)},
                            f"{source} is a finished recording: nothing to recover")
        result = recover_file(source, args.output, force=args.force)
    except RecordingError as exc:
        raise CliError(str(exc)) from None
    s = result.salvage
    payload = {"recovered": True, "file": str(source), "output": str(result.output),
               "messages": s.messages, "lost": s.lost, "source_removed": result.source_removed,
               "kept_because": result.kept_because}
    return ctx.emit(payload, result.describe())


def replay_refusal(path: str, s: RecordingSummary) -> str:
    """Why `path` cannot be replayed ("" if it can).

    An unfinished file is refused even if part of it reads: `recover` makes
    it whole (and indexed, so seeking is quick) without losing its source.
    """
    from recordings.reader import NO_FOOTER
    from recordings.recorder import is_being_recorded

    if is_being_recorded(path):
        return f"{path}: a running session is still recording it; replay it once that session has ended"
    if s.message_count == 0:
        what = "only an MCAP header" if not s.topics and not s.chunk_count else "no readable message"
        damage = f"; {s.problem}" if s.problem and s.problem != NO_FOOTER else ""
        return f"{path}: holds no messages ({what}{damage}); nothing to replay"
    if not s.finished:
        return (f"{path}: unfinished recording ({s.message_count} readable messages; {s.problem}); "
                f"`rhino-lab recover {path}` makes it whole, then replay the recovered file")
    return ""


def run_replay(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.cli.app_cmd import run_app

    if getattr(args, "reenact", False):
        from app.cli.reenact_cmd import run_reenact

        return run_reenact(args, ctx)
    alone = [flag for flag, given in (("--yes", args.yes), ("--json", args.json)) if given]
    if alone:
        raise CliError(f"replay: {', '.join(alone)} goes with --reenact (the app replays without them)")

    with _open(args.FILE) as rec:  # a FIFO, a device or a broken file is refused here
        refusal = replay_refusal(args.FILE, rec.summary)
    if refusal:
        raise CliError(refusal)
    return run_app(ctx, replay=Path(args.FILE))
