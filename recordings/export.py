"""Exports for the lab report: a topic's messages as CSV rows, camera frames as PNG files.

The rows (what a CSV row holds, joint angles in degrees) and the file names
are `recordings.export_rows`'; this module reads the recording, checks the
paths and writes: `write_csvs`, `write_frames` (the frames decoded to PNG,
named by their time, with an `index.csv`) and the app's `export_window`.

Every file is written whole or not at all (`rhino.files`' atomic saver; the
frames go to a temporary folder first), and nothing existing is replaced
without `force`.
"""

from __future__ import annotations

import base64
import binascii
import contextlib
import math
import os
import re
import shutil
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from recordings.errors import RecordingError
from recordings.export_rows import (
    Table,
    csv_file_names,
    csv_text,
    frame_file_name,
    message_data,
    rel_time_text,
    table,
)
from recordings.summary import RawMessage
from rhino.files import output_conflict, save_bytes_file
from rhino.topics.bus import (
    CAMERA_IMAGE,
    COMMAND,
    ENCODERS,
    JOINT_STATES,
    LOG,
    PENDANT,
    PICK_PLACE_OUTCOME,
    PROGRAM,
    SIM_WORLD,
    TOOL_POSE,
    VISION_OBJECTS,
)

CAMERA_TOPIC = CAMERA_IMAGE
INDEX_NAME = "index.csv"
INDEX_COLUMNS = ("index", "file", "time_s", "log_time_ns", "frame_id", "format", "width", "height")
# The topics the app's window export writes (those the file has), one CSV each.
MAIN_TOPICS = (
    JOINT_STATES, ENCODERS, TOOL_POSE, COMMAND, PENDANT, PROGRAM, SIM_WORLD, VISION_OBJECTS, PICK_PLACE_OUTCOME, LOG,
)
_FRAME_NAME = re.compile(r"^frame_\d+\.\d{3}s_\d+\.png$")


class ExportError(RecordingError):
    """An export that cannot be done; nothing was written."""


class NoFrames(ExportError):
    """The recording, or the window asked for, holds no camera frame."""



# --------------------------------------------------------------- checks
def window_ns(start_s: float | None, end_s: float | None, rec_start_ns: int, rec_end_ns: int,
              ) -> tuple[int | None, int | None]:
    """`--start S` / `--end S` (seconds from the recording's start) as log times in ns.

    ExportError for a time that is no number, negative or past the recording's end
    (the message gives the range), or a start after the end.

    >>> window_ns(1.5, None, 10**9, 5 * 10**9)
    (2500000000, None)
    >>> window_ns(1e300, None, 0, 4 * 10**9)
    Traceback (most recent call last):
    recordings.export.ExportError: --start 1e+300: expected seconds from the recording's start, 0 to 4.000 (its length)
    """
    length_ns = max(0, rec_end_ns - rec_start_ns)
    expected = f"expected seconds from the recording's start, 0 to {length_ns / 1e9:.3f} (its length)"
    given = (("start", start_s), ("end", end_s))
    for name, value in given:
        if value is not None and not (math.isfinite(value) and value >= 0):
            raise ExportError(f"--{name} {value:g}: {expected}")
    if start_s is not None and end_s is not None and start_s > end_s:
        raise ExportError(f"--start {start_s:g} is after --end {end_s:g}")
    out = []
    for name, value in given:
        # Compared as seconds before any multiplication: 1e300 s is no overflow, only out of range.
        if value is not None and value > length_ns / 1e9 + 5e-10:
            raise ExportError(f"--{name} {value:g}: {expected}")
        out.append(None if value is None else rec_start_ns + min(length_ns, round(value * 1e9)))
    return out[0], out[1]


def frames_clash(csv_paths: Iterable[Path], frames_dir: Path) -> str:
    """Why the CSVs and the frames folder cannot both be written ("" if they can).

    Checked before anything is written: a CSV at the frames folder's own path, or
    one that would be a file the frames write (their index, a frame).

    >>> frames_clash([Path("out")], Path("out"))
    'export: --csv out is the --frames folder; name two different paths'
    >>> frames_clash([Path("f/index.csv")], Path("f")), frames_clash([Path("a.csv")], Path("f"))
    ("export: --csv f/index.csv would be the frames' index.csv; name another file", '')
    """
    folder = _same_path_key(frames_dir)
    for p in csv_paths:
        key = _same_path_key(p)
        if key == folder:
            return f"export: --csv {p} is the --frames folder; name two different paths"
        if os.path.dirname(key) == folder and (p.name == INDEX_NAME or _FRAME_NAME.match(p.name)):
            return f"export: --csv {p} would be the frames' {p.name}; name another file"
    return ""


def _same_path_key(p: Path) -> str:
    """One spelling for paths naming the same place (`a/../b`, a link to a folder, ./b)."""
    parent = os.path.realpath(os.path.dirname(os.path.abspath(p)))
    return os.path.join(parent, os.path.basename(os.path.abspath(p)))


def frame_files_in(folder: Path) -> list[str]:
    """The names of earlier frames in `folder` (an export there would replace some)."""
    try:
        return sorted(n for n in os.listdir(folder) if _FRAME_NAME.match(n))
    except OSError:
        return []


def recording_refusal(name: str, summary: Any, being_recorded: bool = False) -> str:
    """Why a recording cannot be exported ("" if it can): still recording, or not whole."""
    if being_recorded:
        return f"{name}: a running session is still recording it; export it once that session has ended"
    if not summary.finished:
        return (f"{name}: a truncated recording ({summary.message_count} readable messages; {summary.problem}); "
                f"`rhino-lab recover {name}` writes a whole, indexed copy beside it (this file is kept): "
                "export that copy")
    return ""


def check_new_file(path: Path, force: bool, source: str | Path | None = None) -> None:
    """ExportError unless a file may be written at `path` (replacing one only with `force`)."""
    conflict = output_conflict(path, source)
    if conflict is None:
        return
    reason, detail = conflict
    if reason == "source":
        raise ExportError(f"{path}: that is the recording itself; write the export elsewhere")
    if reason == "folder":
        raise ExportError(f"{path}: the folder {path.parent} does not exist ({detail})")
    if reason == "unreadable":
        raise ExportError(f"{path}: cannot write there: {detail}")
    if reason == "non-file":
        raise ExportError(f"{path}: is {detail}, not a file; name a CSV file (or a folder with several --topic)")
    if not force:
        raise ExportError(f"{path}: already exists; choose another name, or add --force to replace it")


def check_folder(folder: Path, names: Iterable[str], force: bool) -> bool:
    """ExportError unless `names` may be written into `folder`; True if the folder exists already.

    A missing folder is made (its parent must exist); an existing one is used,
    but a file of the same name is replaced only with `force`.
    """
    if os.path.lexists(folder) and not folder.is_dir():
        raise ExportError(f"{folder}: is a file, not a folder; name a new or an existing folder")
    if not folder.exists():
        if not folder.parent.is_dir():
            raise ExportError(f"{folder}: its parent folder {folder.parent} does not exist")
        return False
    if not force:
        taken = [n for n in dict.fromkeys(names) if os.path.lexists(folder / n)]  # in the order given
        if taken:
            shown = ", ".join(taken[:3]) + (f" and {len(taken) - 3} more" if len(taken) > 3 else "")
            raise ExportError(f"{folder}: already holds {shown}; choose another folder, or add --force to replace them")
    return True


# --------------------------------------------------------------- frames
@dataclass(frozen=True)
class FramesResult:
    folder: Path
    count: int
    skipped: tuple[str, ...]  # frames that did not decode, one sentence each


def frame_png(m: RawMessage) -> tuple[bytes, dict[str, Any]]:
    """A camera message's image as PNG bytes, and its index row fields (ExportError if it does not decode)."""
    from recordings.images import decode_image, encode_image

    data = message_data(m)
    try:
        image = decode_image(base64.b64decode(data["data"], validate=True))
    except (KeyError, TypeError, ValueError, binascii.Error, RecordingError) as exc:
        raise ExportError(f"the frame does not decode ({exc})") from None
    meta = {"frame_id": str(data.get("frame_id", "")), "format": str(data.get("format", "")),
            "width": int(image.shape[1]), "height": int(image.shape[0])}
    return encode_image(image, "png"), meta


def require_frames(rec: Any, topic: str = CAMERA_TOPIC, start_ns: int | None = None,
                   end_ns: int | None = None) -> None:
    """NoFrames unless the recording holds messages on `topic` (start_ns <= log time <= end_ns,
    when given); the message lists its topics."""
    if topic not in rec.summary.topics or rec.summary.topics[topic].count == 0:
        raise NoFrames(f"{rec.name}: no frames: it holds no {topic} messages (its topics: "
                       f"{', '.join(rec.summary.topics) or 'none'})")
    if start_ns is not None or end_ns is not None:
        stop = None if end_ns is None else end_ns + 1
        if next(iter(rec.iter_messages([topic], start_ns, stop)), None) is None:
            raise NoFrames(f"{rec.name}: no frames in that time window; nothing written")


def _write_synced(path: Path, data: bytes) -> None:
    """A new file, on the disk before it is renamed into place (a crash leaves no empty frame)."""
    with open(path, "xb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def write_frames(rec: Any, folder: str | Path, *, start_ns: int | None = None, end_ns: int | None = None,
                 force: bool = False, topic: str = CAMERA_TOPIC) -> FramesResult:
    """The frames of `topic` with start_ns <= log time <= end_ns as PNG files in `folder`, and `index.csv`.

    Written into a temporary folder beside it first: a new folder appears
    whole, an existing one gets each file by an atomic rename.
    """
    folder = Path(folder)
    require_frames(rec, topic)
    existed = check_folder(folder, [INDEX_NAME], force)
    tmp: Path | None = None
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".export", dir=folder.parent))
        index_rows: list[dict[str, Any]] = []
        skipped: list[str] = []
        stop = None if end_ns is None else end_ns + 1
        for m in rec.iter_messages([topic], start_ns, stop):
            rel = m.log_time_ns - rec.summary.start_ns
            try:
                png, meta = frame_png(m)
            except ExportError as exc:
                skipped.append(f"frame at {rel_time_text(m.log_time_ns, rec.summary.start_ns)} s: {exc}")
                continue
            name = frame_file_name(len(index_rows), rel)
            _write_synced(tmp / name, png)
            index_rows.append({"index": len(index_rows), "file": name,
                               "time_s": rel_time_text(m.log_time_ns, rec.summary.start_ns),
                               "log_time_ns": m.log_time_ns, **meta})
        if rec.damage:
            raise ExportError(f"{rec.name}: {'; '.join(rec.damage)}; nothing written "
                              f"(`rhino-lab recover {rec.name}` may save the rest)")
        if not index_rows:
            why = f" ({len(skipped)} did not decode)" if skipped else ""
            raise NoFrames(f"{rec.name}: no frames in that time window{why}; nothing written")
        _write_synced(tmp / INDEX_NAME, csv_text(Table(INDEX_COLUMNS, tuple(index_rows))).encode("utf-8"))
        if existed:
            if not force:
                check_folder(folder, [r["file"] for r in index_rows], force)
            for row in index_rows:
                os.replace(tmp / row["file"], folder / row["file"])
            os.replace(tmp / INDEX_NAME, folder / INDEX_NAME)  # last: the index lists only frames that are there
        else:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o777 & ~umask)  # mkdtemp's folder is private; the export is not
            os.rename(tmp, folder)
    except OSError as exc:
        raise ExportError(f"{folder}: cannot write the frames: {exc.strerror or exc}") from None
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return FramesResult(folder, len(index_rows), tuple(skipped))


# ------------------------------------------------------------------ CSV
@dataclass(frozen=True)
class CsvResult:
    topic: str
    path: Path
    rows: int
    columns: int


def topic_table(rec: Any, topic: str, start_ns: int | None = None, end_ns: int | None = None) -> Table:
    """The rows of one topic, start_ns <= log time <= end_ns; ExportError for an unknown topic or damage."""
    if topic not in rec.summary.topics:
        raise ExportError(f"{rec.name}: no topic {topic}; it has {', '.join(rec.summary.topics) or 'no topics'}")
    stop = None if end_ns is None else end_ns + 1
    t = table(rec.iter_messages([topic], start_ns, stop), rec.summary.start_ns)
    if rec.damage:
        raise ExportError(f"{rec.name}: {'; '.join(rec.damage)}; nothing written "
                          f"(`rhino-lab recover {rec.name}` may save the rest)")
    return t


def write_csvs(rec: Any, targets: dict[str, Path], *, start_ns: int | None = None, end_ns: int | None = None,
               force: bool = False, folder: Path | None = None) -> list[CsvResult]:
    """Each topic's CSV at its path; every table is read (and every path checked) before any is written.

    `folder`: the targets' folder, made (after the reading) if it is missing.
    """
    make = folder is not None and not folder.exists()
    if folder is not None:
        check_folder(folder, [p.name for p in targets.values()], force)
    for topic, path in targets.items():
        if topic not in rec.summary.topics:
            topic_table(rec, topic)  # the unknown-topic error
        if not make:
            check_new_file(path, force, rec.name)
    tables = {topic: topic_table(rec, topic, start_ns, end_ns) for topic in targets}
    if make and folder is not None:
        try:
            folder.mkdir()
        except OSError as exc:
            raise ExportError(f"{folder}: cannot make the folder: {exc.strerror or exc}") from None
    out = []
    for topic, path in targets.items():
        t = tables[topic]
        save_bytes_file(path, csv_text(t).encode("utf-8"), f"the CSV of {topic}", ExportError)
        out.append(CsvResult(topic, path, len(t.rows), len(t.columns)))
    return out


def export_window(rec: Any, folder: str | Path, start_ns: int, end_ns: int,
                  topics: Sequence[str] = MAIN_TOPICS) -> tuple[list[CsvResult], FramesResult | None]:
    """The app's export of the timeline's window: the CSV of each of `topics` the file has, and its frames
    (in `frames/`), into `folder` (made if missing; nothing in it is replaced)."""
    folder = Path(folder)
    present = [t for t in topics if t in rec.summary.topics]
    names = csv_file_names(present)
    check_folder(folder, [*names.values(), "frames"], force=False)
    csvs = write_csvs(rec, {t: folder / n for t, n in names.items()}, start_ns=start_ns, end_ns=end_ns,
                      folder=folder)
    frames = None
    # No frames in the file or the window: the CSVs are the export.
    with contextlib.suppress(NoFrames):
        frames = write_frames(rec, folder / "frames", start_ns=start_ns, end_ns=end_ns)
    return csvs, frames
