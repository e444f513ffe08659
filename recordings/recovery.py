"""Recovering an unfinished recording: a linear scan into a new, indexed MCAP file.

Every complete record before the first truncated or damaged one is copied
(schemas, channels, messages, metadata, attachments) through the mcap
`Writer`, which writes a fresh index and summary. The new file is fsync'ed
and read back whole before the original is removed; a file that is not
`NAME.mcap.part` is never removed.

>>> import io
>>> from mcap.writer import Writer
>>> buf = io.BytesIO(); w = Writer(buf); w.start()
>>> cid = w.register_channel("/a", "json", w.register_schema("s", "jsonschema", b"{}"))
>>> for t in range(3): w.add_message(cid, log_time=t, data=b"{}", publish_time=t)
>>> w.flush()                   # a chunk reaches the file, then the process dies
>>> out = io.BytesIO()
>>> salvage_stream(io.BytesIO(buf.getvalue()), out).messages
3
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Chunk, Message, Metadata, Schema
from mcap.writer import CompressionType, Writer

from recordings.errors import NotRecoverableError, RecordingError
from recordings.reader import Recording
from recordings.recorder import PART_SUFFIX, lock_file
from recordings.scan import (
    MAGIC,
    BadRecord,
    RecordScanner,
    check_magic,
    chunk_records,
    parse_record,
)


@dataclass(frozen=True)
class Salvage:
    """What a scan copied, and why it stopped ("" = the file ended cleanly)."""

    messages: int
    schemas: int
    channels: int
    attachments: int
    metadata: int
    stop_reason: str
    bytes_used: int
    library: str = ""


@dataclass(frozen=True)
class RecoveryResult:
    source: Path
    output: Path
    salvage: Salvage
    source_removed: bool

    def describe(self) -> str:
        s = self.salvage
        text = f"recovered {s.messages} messages from {self.source} into {self.output}"
        if s.stop_reason:
            text += f" (the rest was lost: {s.stop_reason})"
        return text


class _Copier:
    """Re-registers schemas and channels (ids may change) and copies records to a Writer."""

    def __init__(self, writer: Writer) -> None:
        self.w = writer
        self.schema_ids: dict[int, int] = {0: 0}
        self.channel_ids: dict[int, int] = {}
        self.pending_channels: dict[int, Channel] = {}
        self.schemas: dict[int, Schema] = {}
        self.counts = {"messages": 0, "attachments": 0, "metadata": 0}

    def add(self, rec: object) -> None:
        if isinstance(rec, Schema):
            if rec.id not in self.schema_ids:
                self.schema_ids[rec.id] = self.w.register_schema(rec.name, rec.encoding, rec.data)
        elif isinstance(rec, Channel):
            if rec.id not in self.channel_ids and rec.schema_id in self.schema_ids:
                self.channel_ids[rec.id] = self.w.register_channel(
                    rec.topic, rec.message_encoding, self.schema_ids[rec.schema_id], dict(rec.metadata)
                )
        elif isinstance(rec, Message):
            cid = self.channel_ids.get(rec.channel_id)
            if cid is None:
                raise BadRecord(f"a message on channel {rec.channel_id}, never defined")
            self.w.add_message(cid, rec.log_time, rec.data, rec.publish_time, rec.sequence)
            self.counts["messages"] += 1
        elif isinstance(rec, Attachment):
            self.w.add_attachment(rec.create_time, rec.log_time, rec.name, rec.media_type, rec.data)
            self.counts["attachments"] += 1
        elif isinstance(rec, Metadata):
            self.w.add_metadata(rec.name, dict(rec.metadata))
            self.counts["metadata"] += 1


def salvage_stream(src: IO[bytes], dst: IO[bytes], name: str = "<stream>") -> Salvage:
    """Copy every readable record of `src` into a new indexed MCAP on `dst`.

    Raises NotRecoverableError for an empty or non-MCAP source, or one
    without a readable Header.
    """
    src.seek(0, os.SEEK_END)
    size = src.tell()
    try:
        check_magic(src, size, name)
    except RecordingError as exc:
        raise NotRecoverableError(str(exc)) from None
    scanner = RecordScanner(src, len(MAGIC), size)
    records = iter(scanner)
    first = next(records, None)
    if first is None or first.opcode != Opcode.HEADER:
        why = scanner.stop_reason or "the first record is not a Header"
        raise NotRecoverableError(f"{name}: nothing to recover: {why}")
    try:
        library = parse_record(first.opcode, first.body).library
    except BadRecord as exc:
        raise NotRecoverableError(f"{name}: nothing to recover: {exc}") from None
    writer = Writer(dst, compression=CompressionType.ZSTD)
    writer.start(profile="", library=library or "rhino-lab recover")
    copier = _Copier(writer)
    stop = ""
    used = scanner.stop_offset
    for raw in records:
        if raw.opcode in (Opcode.DATA_END, Opcode.FOOTER):
            break  # the summary that follows is rebuilt by the writer
        try:
            rec = parse_record(raw.opcode, raw.body)
            if isinstance(rec, Chunk):
                inner = chunk_records(rec)  # the whole chunk or none of it
                for r in inner:
                    copier.add(r)
            elif rec is not None:
                copier.add(rec)
        except BadRecord as exc:
            stop = f"{exc} at byte {raw.offset}"
            break
        used = raw.offset + 9 + len(raw.body)
    if not stop and scanner.stop_reason:
        stop = scanner.stop_reason
    if not any(copier.counts.values()) and len(copier.schema_ids) == 1:
        why = f" ({stop})" if stop else ""
        raise NotRecoverableError(f"{name}: nothing to recover: the file holds only an MCAP header{why}")
    writer.finish()
    return Salvage(
        messages=copier.counts["messages"],
        schemas=len(copier.schema_ids) - 1,
        channels=len(copier.channel_ids),
        attachments=copier.counts["attachments"],
        metadata=copier.counts["metadata"],
        stop_reason=stop,
        bytes_used=used,
        library=library,
    )


def is_finished(path: Path) -> bool:
    """True if `path` is a whole MCAP file with its summary (nothing to recover)."""
    try:
        with Recording.open(path) as rec:
            return rec.summary.indexed and not rec.summary.problem
    except RecordingError:
        return False


def recovered_name(source: Path) -> Path:
    """`X.mcap.part` -> `X.mcap` (if free), otherwise `X.recovered.mcap`, then `X.recovered-2.mcap`..."""
    name = source.name
    stem = name[: -len(PART_SUFFIX)] if name.endswith(PART_SUFFIX) else name
    base = stem[: -len(".mcap")] if stem.endswith(".mcap") else stem
    candidates = [source.with_name(stem)] if name.endswith(PART_SUFFIX) and stem.endswith(".mcap") else []
    candidates.append(source.with_name(f"{base}.recovered.mcap"))
    candidates += [source.with_name(f"{base}.recovered-{i}.mcap") for i in range(2, 1000)]
    for c in candidates:
        if not c.exists():
            return c
    raise RecordingError(f"{source}: no free name for the recovered file")


def recover_file(source: str | Path, output: str | Path | None = None) -> RecoveryResult:
    """Scan `source` into a new indexed file, verify it, then drop `source` if it is a `.part`.

    The new file is written as `OUTPUT.tmp`, fsync'ed, read back whole with
    our reader (every chunk decompressed, counts compared), and only then
    renamed; `source` survives any failure on the way.
    """
    src_path = Path(source)
    out_path = Path(output) if output is not None else recovered_name(src_path)
    tmp_path = out_path.with_name(out_path.name + ".tmp")
    try:
        src = open(src_path, "rb")  # noqa: SIM115
    except OSError as exc:
        raise RecordingError(f"{src_path}: cannot open: {exc.strerror or exc}") from None
    if not lock_file(src):
        src.close()
        raise RecordingError(f"{src_path}: a running session is still writing it; stop that session first")
    try:
        try:
            with open(tmp_path, "wb") as dst:
                salvage = salvage_stream(src, dst, str(src_path))
                dst.flush()
                os.fsync(dst.fileno())
        except OSError as exc:
            raise RecordingError(f"{tmp_path}: cannot write: {exc.strerror or exc}") from None
        _verify(tmp_path, salvage)
        os.replace(tmp_path, out_path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    finally:
        src.close()
    removed = False
    if src_path.name.endswith(PART_SUFFIX):
        src_path.unlink()
        removed = True
    return RecoveryResult(src_path, out_path, salvage, removed)


def _verify(path: Path, salvage: Salvage) -> None:
    """Read the new file back whole; raise if it does not hold what was copied."""
    with Recording.open(path) as rec:
        s = rec.summary
        if not s.indexed or s.problem:
            raise RecordingError(f"{path}: the recovered file does not read back ({s.problem})")
        n = sum(1 for _ in rec.iter_messages())
    if n != salvage.messages or s.message_count != salvage.messages:
        raise RecordingError(f"{path}: wrote {salvage.messages} messages but read back {n}")


def stale_parts(folder: Path, *, min_age_s: float = 5.0) -> list[Path]:
    """`.mcap.part` files in `folder` that no running recorder holds.

    A live recorder keeps an exclusive lock on its file; where locks are not
    available, files touched in the last `min_age_s` are taken to be live.
    """
    out = []
    for p in sorted(folder.glob(f"*.mcap{PART_SUFFIX}")):
        try:
            with open(p, "rb") as f:
                if not lock_file(f):
                    continue
        except OSError:
            continue
        try:
            if time.time() - p.stat().st_mtime < min_age_s and not _has_flock():
                continue
        except OSError:
            continue
        out.append(p)
    return out


def _has_flock() -> bool:
    from recordings import recorder

    return recorder.fcntl is not None


def recover_folder(folder: Path) -> tuple[list[RecoveryResult], list[str]]:
    """Recover every stale `.part` in `folder`: (results, problems), never raising."""
    results, problems = [], []
    if not folder.is_dir():
        return results, problems
    for p in stale_parts(folder):
        try:
            results.append(recover_file(p))
        except NotRecoverableError as exc:
            # Nothing in it to lose: move it aside so that every start does not retry it.
            aside = p.with_name(p.name + ".unreadable")
            try:
                os.replace(p, aside)
                problems.append(f"{exc}; moved to {aside.name}")
            except OSError:
                problems.append(str(exc))
        except RecordingError as exc:
            problems.append(str(exc))
    return results, problems


__all__ = [
    "RecoveryResult", "Salvage", "is_finished", "recover_file", "recover_folder",
    "recovered_name", "salvage_stream", "stale_parts",
]
