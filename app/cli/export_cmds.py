"""`rhino-lab export FILE --topic T --csv OUT` and `--frames DIR`: a recording's data for the lab report.

`--csv` writes one row per message of the topic: `time_s` (from the
recording's start), `log_time_ns`, then the message's fields flattened
(`recordings/export.py` says how; joint angles in degrees). One `--topic`:
OUT is the CSV file (or an existing folder to put `TOPIC.csv` in). Several
`--topic`: OUT is a folder (made if missing) with one CSV a topic, named
after it (`/robot/joint_states` -> `robot_joint_states.csv`). `--frames DIR`
writes the camera frames as PNG, named by their time, with `index.csv`.
`--start S` / `--end S` keep a window (seconds from the start, 0 to the
recording's length). Nothing is replaced without `--force` (a symbolic link is
replaced itself, never the file it points to); every output is checked before
anything is written: a refused export writes nothing.
"""

from __future__ import annotations

import argparse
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
        "Nothing is replaced without --force (a symbolic link is replaced itself, never the file it points to); "
        "a refused export writes nothing.",
    )
    p.add_argument("FILE", help="an MCAP recording")
    p.add_argument("--topic", action="append", metavar="T", help="a topic to write as CSV (may be repeated)")
    p.add_argument("--csv", metavar="OUT", help="the CSV file (one --topic) or folder (several)")
    p.add_argument("--frames", metavar="DIR", help="write the camera frames as PNG into this folder")
    p.add_argument("--start", type=float, metavar="S", help="only messages from S seconds after the start (0 to the recording's length)")
    p.add_argument("--end", type=float, metavar="S", help="only messages up to S seconds after the start (0 to the recording's length)")
    p.add_argument("--force", action="store_true", help="replace files that exist already")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=run_export)


def csv_targets(out: Path, topics: list[str]) -> dict[str, Path]:
    """Where each topic's CSV goes: OUT itself for one topic (unless OUT is a folder), else OUT/NAME.csv."""
    from recordings.export_rows import csv_file_names

    names = csv_file_names(topics)
    if len(topics) == 1 and not out.is_dir():
        return {topics[0]: out}
    return {t: out / n for t, n in names.items()}


def run_export(args: argparse.Namespace, ctx: CliContext) -> int:
    from app.cli.recording_files import open_recording
    from recordings.errors import RecordingError
    from recordings.export import (
        INDEX_NAME,
        check_folder,
        frame_files_in,
        frames_clash,
        recording_refusal,
        require_frames,
        window_ns,
        write_csvs,
        write_frames,
    )
    from recordings.recorder import is_being_recorded

    topics = list(dict.fromkeys(args.topic or []))
    if topics and not args.csv:
        raise CliError("export: --topic needs --csv OUT (the file, or the folder with several --topic)")
    if not args.csv and not args.frames:
        raise CliError("export: nothing to write: give --csv OUT with --topic T, or --frames DIR (or both)")
    with open_recording(args.FILE) as rec:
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
        try:
            start_ns, end_ns = window_ns(args.start, args.end, rec.summary.start_ns, rec.summary.end_ns)
            targets = csv_targets(Path(args.csv), topics) if args.csv else {}
            if args.frames:  # every refusal of the frames before a CSV is written
                frames_dir = Path(args.frames)
                clash = frames_clash(targets.values(), frames_dir)
                if clash:
                    raise CliError(clash)
                require_frames(rec, start_ns=start_ns, end_ns=end_ns)
                check_folder(frames_dir, [INDEX_NAME, *frame_files_in(frames_dir)], args.force)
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
