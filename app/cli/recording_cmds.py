"""`rhino-lab info|cat|recover|replay FILE`.

`info` prints what `mcap info` does (duration, topics with counts and
schemas, compression, chunks); `cat` prints messages as JSON lines in
log-time order; `recover` turns an unfinished recording into an indexed
file. All three work on any MCAP file. `replay` opens the app on a recording
(or, with `--reenact`, app/cli/reenact_cmd.py). Recording a robot command's
session is app/cli/recording_session.py.
"""

from __future__ import annotations

import argparse
import base64
import contextlib
import json
import sys
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

from app.cli.context import CliContext, CliError, printable
from app.cli.recording_files import open_recording, replay_refusal
from rhino.numbers import duration_text

if TYPE_CHECKING:
    from recordings.reader import RawMessage, Recording, RecordingSummary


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


# --------------------------------------------------------------------- info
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

    with open_recording(args.FILE) as rec:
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

    with open_recording(args.FILE) as rec:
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


def run_replay(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.cli.app_cmd import run_app

    if getattr(args, "reenact", False):
        from app.cli.reenact_cmd import run_reenact

        return run_reenact(args, ctx)
    alone = [flag for flag, given in (("--yes", args.yes), ("--json", args.json)) if given]
    if alone:
        raise CliError(f"replay: {', '.join(alone)} goes with --reenact (the app replays without them)")

    with open_recording(args.FILE) as rec:  # a FIFO, a device or a broken file is refused here
        refusal = replay_refusal(args.FILE, rec.summary)
    if refusal:
        raise CliError(refusal)
    return run_app(ctx, replay=Path(args.FILE))
