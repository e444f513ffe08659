"""Recovering an unfinished recording: a linear scan into a new, indexed MCAP file.

Every complete record is copied (schemas, channels, messages, metadata,
attachments) through the mcap `Writer`, which writes a fresh index and
summary. A damaged chunk whose length is sound is skipped; the messages of
a chunk cut by the end of the file that still decode whole are kept. The
new file never replaces an existing one without `force`, and is fsync'ed
and read back whole before the original is removed; the original is
removed only if it is `NAME.mcap.part` and nothing readable in it is lost.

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
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO

from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Chunk, Header, Message, Metadata, Schema
from mcap.writer import CompressionType, Writer

from recordings.errors import NotRecoverableError, RecordingError
from recordings.paths import check_output_path, open_recording_file
from recordings.reader import Recording
from recordings.recorder import PART_SUFFIX, fsync_dir, lock_file
from recordings.scan import (
    MAGIC,
    BadRecord,
    RawRecord,
    RecordScanner,
    check_magic,
    chunk_prefix,
    chunk_prefix_records,
    chunk_records,
    parse_as,
    parse_record,
)


@dataclass(frozen=True)
class Salvage:
    """What a scan copied, and why it stopped ("" = the file ended cleanly).

    `skipped` lists damaged chunks that were passed over (the file went on
    after them), `repaired` chunk lengths read from the chunk's own fields; `cut_messages` is how many messages came out of a chunk cut
    by the end of the file (or by a length that runs past it).
    """

    messages: int
    schemas: int
    channels: int
    attachments: int
    metadata: int
    stop_reason: str
    bytes_used: int
    library: str = ""
    skipped: tuple[str, ...] = ()
    cut_messages: int = 0
    repaired: tuple[str, ...] = ()  # damaged chunk lengths read by the chunk's own fields

    @property
    def lost(self) -> str:
        """Everything that was not copied, in words ("" if nothing)."""
        return "; ".join([*self.skipped, *([self.stop_reason] if self.stop_reason else [])])


@dataclass(frozen=True)
class RecoveryResult:
    source: Path
    output: Path
    salvage: Salvage
    source_removed: bool
    kept_because: str = ""  # why the source stays ("" when removed)

    def describe(self) -> str:
        s = self.salvage
        text = f"recovered {s.messages} messages from {self.source} into {self.output}"
        if s.repaired:
            text += f" (repaired: {'; '.join(s.repaired)})"
        if s.lost:
            text += f" (the rest was lost: {s.lost})"
        if self.source_removed:
            text += f"; removed {self.source.name}: the new file holds every message that could be read from it"
        else:
            text += f"; {self.source} is kept ({self.kept_because})"
        return text


class _Copier:
    """Re-registers schemas and channels (ids may change) and copies records to a Writer.

    Once a damaged chunk was skipped, a later message on a channel that
    chunk defined is dropped (counted in `orphans`) instead of ending the copy.
    """

    def __init__(self, writer: Writer) -> None:
        self.w = writer
        self.schema_ids: dict[int, int] = {0: 0}
        self.channel_ids: dict[int, int] = {}
        self.counts = {"messages": 0, "attachments": 0, "metadata": 0}
        self.lenient = False
        self.orphans = 0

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
                if self.lenient:
                    self.orphans += 1
                    return
                raise BadRecord(f"a message on channel {rec.channel_id}, never defined")
            self.w.add_message(cid, rec.log_time, rec.data, rec.publish_time, rec.sequence)
            self.counts["messages"] += 1
        elif isinstance(rec, Attachment):
            self.w.add_attachment(rec.create_time, rec.log_time, rec.name, rec.media_type, rec.data)
            self.counts["attachments"] += 1
        elif isinstance(rec, Metadata):
            self.w.add_metadata(rec.name, dict(rec.metadata))
            self.counts["metadata"] += 1


def _copy_cut_chunk(copier: _Copier, cut: RawRecord, size: int) -> tuple[int, str]:
    """Copy what decodes whole from a chunk cut by the end of the file: (messages, why it stopped)."""
    before = copier.counts["messages"]
    try:
        for rec in chunk_prefix_records(chunk_prefix(cut.body)):
            copier.add(rec)
        note = ""
    except BadRecord as exc:
        note = f"; then {exc}"
    n = copier.counts["messages"] - before
    return n, (
        f"the last chunk (at byte {cut.offset}) was cut at byte {size}: {n} messages of it recovered "
        f"(a cut chunk has no CRC to check them against){note}"
    )


def salvage_stream(src: IO[bytes], dst: IO[bytes], name: str = "<stream>") -> Salvage:
    """Copy every readable record of `src` into a new indexed MCAP on `dst`.

    A damaged chunk whose record length is sound is skipped and the copy goes
    on after it; a chunk cut by the end of the file gives the messages that
    decode whole from what is left of it. Raises NotRecoverableError for an
    empty or non-MCAP source, or one without a readable Header.
    """
    src.seek(0, os.SEEK_END)
    size = src.tell()
    try:
        check_magic(src, size, name)
    except RecordingError as exc:
        raise NotRecoverableError(str(exc)) from None
    scanner = RecordScanner(src, len(MAGIC), size, keep_cut_chunk=True)
    records = iter(scanner)
    first = next(records, None)
    if first is None or first.opcode != Opcode.HEADER:
        why = scanner.stop_reason or "the first record is not a Header"
        raise NotRecoverableError(f"{name}: nothing to recover: {why}")
    try:
        library = parse_as(Header, first.opcode, first.body).library
    except BadRecord as exc:
        raise NotRecoverableError(f"{name}: nothing to recover: {exc}") from None
    writer = Writer(dst, compression=CompressionType.ZSTD)
    writer.start(profile="", library=library or "rhino-lab recover")
    copier = _Copier(writer)
    stop = ""
    skipped: list[str] = []
    used = scanner.stop_offset
    for raw in records:
        if raw.opcode in (Opcode.DATA_END, Opcode.FOOTER):
            break  # the summary that follows is rebuilt by the writer
        try:
            rec = parse_record(raw.opcode, raw.body)
            if isinstance(rec, Chunk):
                try:
                    inner = chunk_records(rec)  # the whole chunk or none of it
                except BadRecord as exc:
                    # Its length was sound, so the next record starts where it ends.
                    skipped.append(f"skipped {exc} at byte {raw.offset}")
                    copier.lenient = True
                    inner = []
                for r in inner:
                    copier.add(r)
            elif rec is not None:
                copier.add(rec)
        except BadRecord as exc:
            stop = f"{exc} at byte {raw.offset}"
            break
        used = raw.offset + 9 + len(raw.body)
    cut_messages = 0
    if not stop and scanner.cut_chunk is not None:
        cut_messages, stop = _copy_cut_chunk(copier, scanner.cut_chunk, size)
    elif not stop and scanner.stop_reason:
        stop = scanner.stop_reason
    if copier.orphans:
        skipped.append(f"skipped {copier.orphans} messages on channels that only a skipped chunk defined")
    if not any(copier.counts.values()) and len(copier.schema_ids) == 1:
        why = "; ".join([*skipped, *([stop] if stop else [])])
        raise NotRecoverableError(
            f"{name}: nothing to recover: the file holds only an MCAP header" + (f" ({why})" if why else "")
        )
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
        skipped=tuple(skipped),
        cut_messages=cut_messages,
        repaired=tuple(scanner.repairs),
    )


def is_finished(path: Path) -> bool:
    """True if `path` is a whole MCAP file with its summary and every message reads (nothing to recover)."""
    try:
        with Recording.open(path) as rec:
            if not rec.summary.indexed or rec.summary.problem:
                return False
            n = sum(1 for _ in rec.iter_messages())  # the index may point at a damaged chunk
            return not rec.damage and n == rec.summary.message_count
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


def recover_file(source: str | Path, output: str | Path | None = None, *, force: bool = False) -> RecoveryResult:
    """Scan `source` into a new indexed file, verify it, then drop `source` if that loses nothing.

    `output` defaults to a free name beside `source`. An existing `output`
    is refused unless `force`; a directory, a device or `source` itself (by
    any name) is always refused. The new file is written under a temporary
    name, fsync'ed, read back whole (every chunk decompressed, counts
    compared) and only then put in place. `source` is removed only if it is
    a `.part`, and the new file holds at least one message and at least as
    many as our reader finds in `source`, and no damaged chunk was skipped.
    """
    src_path = Path(source)
    src = open_recording_file(src_path)
    try:
        out_path = Path(output) if output is not None else recovered_name(src_path)
        check_output_path(out_path, src_path, force=force)
        if not lock_file(src):
            raise RecordingError(f"{src_path}: a running session is still writing it; stop that session first")
        tmp_path, dst = _create_temp(out_path)
        try:
            try:
                with dst:
                    salvage = salvage_stream(src, dst, str(src_path))
                    dst.flush()
                    os.fsync(dst.fileno())
            except OSError as exc:
                raise RecordingError(
                    f"{out_path}: cannot write the recovered file: {exc.strerror or exc}; {src_path} is kept"
                ) from None
            read_back = _verify(tmp_path, salvage)
            _put_in_place(tmp_path, out_path, src_path, force=force)
        except BaseException:
            tmp_path.unlink(missing_ok=True)
            raise
        readable = _readable_messages(src)
    finally:
        src.close()
    kept = _why_keep(src_path, salvage, read_back, readable)
    if not kept:
        try:
            src_path.unlink()
        except OSError as exc:
            kept = f"cannot remove it: {exc.strerror or exc}"
    return RecoveryResult(src_path, out_path, salvage, not kept, kept)


def _why_keep(source: Path, salvage: Salvage, read_back: int, readable: int) -> str:
    """Why `source` must stay after a recovery ("" if it may go)."""
    if not source.name.endswith(PART_SUFFIX):
        return f"only a {PART_SUFFIX} file is removed after recovery"
    if read_back == 0:
        return "no message was recovered from it"
    if read_back < readable:
        return f"the new file holds {read_back} messages, fewer than the {readable} readable in it"
    if salvage.skipped or salvage.repaired:
        return "damaged parts were skipped or repaired; other tools may read more of it"
    return ""


def _create_temp(out_path: Path) -> tuple[Path, IO[bytes]]:
    """A new, exclusive file beside `out_path` to write into (never an existing one)."""
    for i in range(100):
        tmp = out_path.with_name(f"{out_path.name}.tmp" if i == 0 else f"{out_path.name}.tmp-{i}")
        try:
            return tmp, open(tmp, "xb")  # noqa: SIM115 - closed by the caller
        except FileExistsError:
            continue
        except OSError as exc:
            raise RecordingError(
                f"{out_path}: cannot write the recovered file there: {exc.strerror or exc}"
            ) from None
    raise RecordingError(f"{out_path}: no free temporary name beside it")


def _put_in_place(tmp: Path, out: Path, source: Path, *, force: bool) -> None:
    """Rename `tmp` to `out`; without `force` never over a file that appeared meanwhile."""
    check_output_path(out, source, force=force)  # again: the scan took a while
    try:
        if force:
            os.replace(tmp, out)
        else:
            try:
                os.link(tmp, out)  # fails if `out` exists: no window to clobber it
            except FileExistsError:
                raise RecordingError(f"{out}: exists already; choose another name, or add --force") from None
            except OSError:  # a file system without hard links
                if os.path.lexists(out):
                    raise RecordingError(f"{out}: exists already; choose another name, or add --force") from None
                os.replace(tmp, out)
            else:
                tmp.unlink()
    except OSError as exc:
        raise RecordingError(f"{out}: cannot put the recovered file there: {exc.strerror or exc}") from None
    fsync_dir(out.parent)


def _readable_messages(src: IO[bytes]) -> int:
    """How many messages our reader finds in the source (0 if it reads none)."""
    try:
        return Recording(src, "source").summary.message_count
    except RecordingError:
        return 0


def _verify(path: Path, salvage: Salvage) -> int:
    """Read the new file back whole; its message count, or raise if it does not hold what was copied."""
    with Recording.open(path) as rec:
        s = rec.summary
        if not s.indexed or s.problem:
            raise RecordingError(f"{path}: the recovered file does not read back ({s.problem})")
        n = sum(1 for _ in rec.iter_messages())
        if rec.damage:
            raise RecordingError(f"{path}: the recovered file does not read back ({'; '.join(rec.damage)})")
    if n != salvage.messages or s.message_count != salvage.messages:
        raise RecordingError(f"{path}: wrote {salvage.messages} messages but read back {n}")
    return n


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
    """Recover every stale `.part` in `folder`: (results, problems), never raising.

    The rules are `recover_file`'s. A `.part` that must be kept is renamed
    (`.part.kept`, or `.part.unreadable` if nothing in it could be read) so
    that the next start does not recover it again; nothing is removed.
    """
    results: list[RecoveryResult] = []
    problems: list[str] = []
    if not folder.is_dir():
        return results, problems
    for p in stale_parts(folder):
        try:
            result = recover_file(p)
        except NotRecoverableError as exc:
            aside = _move_aside(p, ".unreadable")
            problems.append(f"{exc}; moved to {aside.name}" if aside else str(exc))
            continue
        except RecordingError as exc:
            problems.append(str(exc))
            continue
        if not result.source_removed:
            aside = _move_aside(p, ".kept")
            if aside:
                why = f"{result.kept_because}; renamed {aside.name} so that the next start leaves it alone"
                result = replace(result, kept_because=why)
        results.append(result)
    return results, problems


def _move_aside(path: Path, suffix: str) -> Path | None:
    """Rename `path` to `path + suffix` (never over an existing file); None if it cannot."""
    aside = path.with_name(path.name + suffix)
    try:
        os.link(path, aside)
    except OSError:
        return None
    try:
        path.unlink()
    except OSError:
        aside.unlink(missing_ok=True)
        return None
    return aside


__all__ = [
    "RecoveryResult", "Salvage", "is_finished", "recover_file", "recover_folder",
    "recovered_name", "salvage_stream", "stale_parts",
]
