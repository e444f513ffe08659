"""`rhino-lab export FILE --topic T --csv OUT` and `--frames DIR`: a recording's data for the lab report.

`--csv` writes one row per message of the topic: `time_s` (from the
recording's start), `log_time_ns`, then the message's fields flattened
(`recordings/export.py` says how; joint angles in degrees). One `--topic`:
OUT is the CSV file (or an existing folder to put `TOPIC.csv` in). Several
`--topic`: OUT is a folder (made if missing) with one CSV a topic, named
after it (`/robot/joint_states` -> `robot_joint_states.csv`). `--frames DIR`
writes the camera frames as PNG, named by their time, with `index.csv`.
`--start S` / `--end S` keep a window (seconds from the start). Nothing is
replaced without `--force`; every output is checked before anything is written.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from app.cli.context import CliContext, CliError, printable


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "export",
        help="write a recording's topics as CSV, its camera frames as PNG (for the lab report)",
        description="One row per message: time_s (from the recording's start), log_time_ns, the message's "
        "fields flattened with dotted names (lists indexed; joint angles in degrees). With one --topic, "
        "--csv OUT is the CSV file; with several, a folder holding one CSV a topic (named after it). "
        "--frames DIR writes the camera frames as PNG files named by their time, and DIR/index.csv. "
        "Nothing is replaced without --force.",
    )
    p.add_argument("FILE", help="an MCAP recording")
    p.add_argument("--topic", action="append", metavar="T", help="a topic to write as CSV (may be repeated)")
    p.add_argument("--csv", metavar="OUT", help="the CSV file (one --topic) or folder (several)")
    p.add_argument("--frames", metavar="DIR", help="write the camera frames as PNG into this folder")
    p.add_argument("--start", type=float, metavar="S", help="only messages from S seconds after the start")
    p.add_argument("--end", type=float, metavar="S", help="only messages up to S seconds after the start")
    p.add_argument("--force", action="store_true", help="replace files that exist already")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=run_export)


def _window_ns(args: argparse.Namespace, start_ns: int) -> tuple[int | None, int | None]:
    for name in ("start", "end"):
        value = getattr(args, name)
        if value is not None and not (math.isfinite(value) and value >= 0):
            raise CliError(f"export: --{name} {value:g}: expected seconds from the recording's start (0 or more)")
    if args.start is not None and args.end is not None and args.start > args.end:
        raise CliError(f"export: --start {args.start:g} is after --end {args.end:g}")
    lo = None if args.start is None else start_ns + round(args.start * 1e9)
    hi = None if args.end is None else start_ns + round(args.end * 1e9)
    return lo, hi


def csv_targets(out: Path, topics: list[str]) -> dict[str, Path]:
    """Where each topic's CSV goes: OUT itself for one topic (unless OUT is a folder), else OUT/NAME.csv."""
    from recordings.export import csv_file_names

    names = csv_file_names(topics)
    if len(topics) == 1 and not out.is_dir():
        return {topics[0]: out}
    return {t: out / n for t, n in names.items()}


def run_export(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.cli.recording_cmds import _open
    from recordings.errors import RecordingError
    from recordings.export import (
        INDEX_NAME,
        check_folder,
        recording_refusal,
        require_frames,
        write_csvs,
        write_frames,
    )
    from recordings.recorder import is_being_recorded

    topics = list(dict.fromkeys(args.topic or []))
    if topics and not args.csv:
        raise CliError("export: --topic needs --csv OUT (the file, or the folder with several --topic)")
    if not args.csv and not args.frames:
        raise CliError("export: nothing to write: give --csv OUT with --topic T, or --frames DIR (or both)")
    with _open(args.FILE) as rec:
        have = ", ".join(rec.summary.topics) or "no topics"
        if args.csv and not topics:
            raise CliError(f"export: --csv needs --topic T (the topics of {args.FILE}: {have})")
        # A truncated file first: what is cut off may be why a topic is missing.
        refusal = recording_refusal(args.FILE, rec.summary, is_being_recorded(args.FILE))
        if refusal:
            raise CliError(refusal)
        unknown = [t for t in topics if t not in rec.summary.topics]
        if unknown:
            raise CliError(f"{args.FILE}: no topic {', '.join(unknown)}; it has {have}")
        start_ns, end_ns = _window_ns(args, rec.summary.start_ns)
        try:
            targets = csv_targets(Path(args.csv), topics) if args.csv else {}
            if args.frames:
                frames_dir = Path(args.frames)
                require_frames(rec)  # before a CSV is written
                check_folder(frames_dir, [INDEX_NAME], args.force)  # before a CSV is written
                if any(p.resolve() == frames_dir.resolve() / INDEX_NAME for p in targets.values()):
                    raise CliError(f"export: --csv {args.csv} would be the frames' {INDEX_NAME}; name another file")
            folder = Path(args.csv) if args.csv and (len(topics) > 1 or Path(args.csv).is_dir()) else None
            csvs = write_csvs(rec, targets, start_ns=start_ns, end_ns=end_ns, force=args.force, folder=folder)
            frames = write_frames(rec, frames_dir, start_ns=start_ns, end_ns=end_ns,
                                  force=args.force) if args.frames else None
        except RecordingError as exc:
            raise CliError(str(exc)) from None
        except OSError as exc:
            raise CliError(f"export: cannot write: {exc.strerror or exc}") from None
    payload: dict = {"file": args.FILE,
                     "csv": [{"topic": r.topic, "path": str(r.path), "rows": r.rows, "columns": r.columns}
                             for r in csvs]}
    lines = [f"wrote {r.rows} rows ({r.columns} columns) of {r.topic} to {r.path}" for r in csvs]
    if frames is not None:
        payload["frames"] = {"folder": str(frames.folder), "count": frames.count, "skipped": list(frames.skipped)}
        lines.append(f"wrote {frames.count} frames (PNG) and {INDEX_NAME} to {frames.folder}")
        if not ctx.json:
            for note in frames.skipped:
                print(f"rhino-lab: skipped the {printable(note)}", file=sys.stderr)
    return ctx.emit(payload, "\n".join(lines))
