"""Reading any MCAP file: summary cached at open, messages in log-time order, seek by time.

With a summary and chunk index (what `Writer.finish()` leaves) nothing but
the summary is read at open; without them (a crashed `.part`, a file from a
writer that writes no index, messages outside chunks) one linear scan builds
the same block index. Chunks may be zstd, lz4 or uncompressed. A damaged
tail ends the data where the damage starts: `summary.problem` says so.

>>> import io
>>> from mcap.writer import Writer
>>> buf = io.BytesIO(); w = Writer(buf); w.start()
>>> sid = w.register_schema("s", "jsonschema", b"{}")
>>> cid = w.register_channel("/a", "json", sid)
>>> w.add_message(cid, log_time=2_000_000_000, data=b"{}", publish_time=0); w.finish()
>>> rec = Recording(buf, name="demo")
>>> rec.summary.topics["/a"].count, [m.log_time_ns for m in rec.iter_messages()]
(1, [2000000000])
"""

from __future__ import annotations

import bisect
import heapq
import io
import itertools
import os
import struct
import zlib
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    Footer,
    Header,
    Message,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
)

from recordings.errors import RecordingError
from recordings.paths import open_recording_file
from recordings.scan import (
    FOOTER_RECORD,
    MAGIC,
    BadRecord,
    RawRecord,
    RecordScanner,
    check_magic,
    chunk_prefix,
    chunk_prefix_records,
    chunk_records,
    opname,
    parse_as,
    parse_record,
)
from recordings.summary import RawMessage, RecordingSummary, TopicSummary

# The problem of a file that simply stops (a crash, or a session still recording).
NO_FOOTER = "the file ends without a Footer: it was not finished (rhino-lab recover FILE)"
# Consecutive messages outside chunks are grouped into blocks of about this size.
_RUN_BYTES = 1 << 20


@dataclass(frozen=True, order=True)
class _Block:
    """A byte range holding messages with log times in [start_ns, end_ns]."""

    start_ns: int
    end_ns: int
    offset: int
    length: int
    partial: bool = False  # a chunk cut by the end of the file: only its whole messages count


class Recording:
    """An open MCAP file. Not thread-safe: one reader per thread.

    `Recording.open(path)` raises RecordingError with a clear message for a
    file that is empty, not MCAP, or that holds no readable record at all.
    """

    def __init__(self, stream: IO[bytes], name: str = "<stream>", *, close: bool = False) -> None:
        self._stream = stream
        self._close = close
        self.name = name
        stream.seek(0, os.SEEK_END)
        self.size = stream.tell()
        check_magic(stream, self.size, name)
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._metadata: list[tuple[str, dict[str, str]]] | None = None
        self._attachments: list[Any] | None = None
        self._blocks: list[_Block] = []
        self._extra_offsets: list[int] | None = None  # metadata/attachment records, from the index
        self.damage: list[str] = []  # blocks that did not read while iterating (what was skipped)
        self.summary = self._open_indexed() or self._open_by_scan()
        self._blocks.sort()
        self._block_starts = [b.start_ns for b in self._blocks]

    @classmethod
    def open(cls, path: str | Path) -> Recording:
        p = Path(path)
        f = open_recording_file(p)  # a regular file, or a RecordingError that says what it is
        try:
            return cls(f, str(p), close=True)
        except BaseException:
            f.close()
            raise

    def close(self) -> None:
        if self._close:
            self._stream.close()

    def __enter__(self) -> Recording:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------ opening
    def _open_indexed(self) -> RecordingSummary | None:
        """The summary section, if the file ends with a footer that points to one."""
        if self.size < 2 * len(MAGIC) + FOOTER_RECORD:
            return None
        self._stream.seek(self.size - len(MAGIC))
        if self._stream.read(len(MAGIC)) != MAGIC:
            return None
        footer_at = self.size - len(MAGIC) - FOOTER_RECORD
        scanner = RecordScanner(self._stream, footer_at, self.size - len(MAGIC))
        raws = list(scanner)
        if len(raws) != 1 or raws[0].opcode != Opcode.FOOTER:
            return None
        try:
            footer = parse_as(Footer, Opcode.FOOTER, raws[0].body)
        except BadRecord:
            return None
        if not (len(MAGIC) < footer.summary_start < footer_at):
            return None
        self._stream.seek(footer.summary_start)
        summary_bytes = self._stream.read(footer_at - footer.summary_start)
        if footer.summary_crc != 0:
            crc = zlib.crc32(summary_bytes)
            crc = zlib.crc32(
                struct.pack("<BQQQ", Opcode.FOOTER, 20, footer.summary_start, footer.summary_offset_start), crc
            )
            if crc != footer.summary_crc:
                return None  # a damaged summary: the scan rebuilds it from the data
        stats: Statistics | None = None
        chunk_indexes: list[ChunkIndex] = []
        n_attach = n_meta = 0
        extra_offsets: list[int] = []
        summary_scan = RecordScanner(io.BytesIO(summary_bytes), 0, len(summary_bytes))
        try:
            for raw in summary_scan:
                rec = parse_record(raw.opcode, raw.body)
                if isinstance(rec, Schema):
                    self._schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    self._channels[rec.id] = rec
                elif isinstance(rec, Statistics):
                    stats = rec
                elif isinstance(rec, ChunkIndex):
                    chunk_indexes.append(rec)
                elif isinstance(rec, AttachmentIndex):
                    n_attach += 1
                    extra_offsets.append(rec.offset)
                elif isinstance(rec, MetadataIndex):
                    n_meta += 1
                    extra_offsets.append(rec.offset)
        except BadRecord:
            return None
        if summary_scan.stop_reason or stats is None:
            return None
        if not chunk_indexes and stats.message_count > 0:
            return None  # messages outside chunks: only a scan finds them
        for ci in chunk_indexes:
            if ci.chunk_start_offset + ci.chunk_length > self.size:
                return None
            self._blocks.append(
                _Block(ci.message_start_time, ci.message_end_time, ci.chunk_start_offset, ci.chunk_length)
            )
        self._extra_offsets = sorted(o for o in extra_offsets if 0 < o < self.size)
        counts = {self._channels[cid].topic: 0 for cid in self._channels}
        for cid, n in stats.channel_message_counts.items():
            if cid in self._channels:
                counts[self._channels[cid].topic] = counts.get(self._channels[cid].topic, 0) + n
        compression = Counter(ci.compression or "none" for ci in chunk_indexes)
        return RecordingSummary(
            start_ns=stats.message_start_time,
            end_ns=stats.message_end_time,
            message_count=stats.message_count,
            topics=self._topic_summaries(counts),
            chunk_count=len(chunk_indexes),
            compression=dict(compression),
            indexed=True,
            finished=True,
            attachment_count=stats.attachment_count or n_attach,
            metadata_count=stats.metadata_count or n_meta,
            library=self._library(),
        )

    def _library(self) -> str:
        scanner = RecordScanner(self._stream, len(MAGIC), self.size)
        for raw in scanner:
            if raw.opcode == Opcode.HEADER:
                try:
                    return parse_as(Header, raw.opcode, raw.body).library
                except BadRecord:
                    return ""
            break
        return ""

    def _open_by_scan(self) -> RecordingSummary:
        """One pass over every record: schemas, channels, counts and the block index."""
        self._schemas.clear()
        self._channels.clear()
        self._blocks.clear()
        counts: Counter[int] = Counter()
        compression: Counter[str] = Counter()
        start_ns = end_ns = None
        n_messages = n_attach = n_meta = 0
        finished = False
        problem = ""
        library = ""
        run: list[int] = []  # [start_ns, end_ns, offset, end_offset] of the current run

        def close_run() -> None:
            if run:
                self._blocks.append(_Block(run[0], run[1], run[2], run[3] - run[2]))
                run.clear()

        scanner = RecordScanner(self._stream, len(MAGIC), self.size, keep_cut_chunk=True)
        saw_header = False
        skipped: list[str] = []
        for raw in scanner:
            if not saw_header and raw.opcode != Opcode.HEADER:
                problem = f"the first record is {opname(raw.opcode)}, not a Header"
                break
            try:
                rec = parse_record(raw.opcode, raw.body)
            except BadRecord as exc:
                problem = f"{exc} at byte {raw.offset}"
                break
            if not saw_header:
                saw_header = True
                if isinstance(rec, Header):  # it is one: its opcode was checked above
                    library = rec.library
                continue
            end_offset = raw.offset + 9 + len(raw.body)
            if isinstance(rec, Message):
                times = [rec.log_time]
                if rec.channel_id not in self._channels:
                    problem = f"a message at byte {raw.offset} on channel {rec.channel_id}, never defined"
                    break
                counts[rec.channel_id] += 1
                if run and end_offset - run[2] > _RUN_BYTES:
                    close_run()
                if run:
                    run[0], run[1], run[3] = min(run[0], rec.log_time), max(run[1], rec.log_time), end_offset
                else:
                    run.extend([rec.log_time, rec.log_time, raw.offset, end_offset])
            elif isinstance(rec, Chunk):
                close_run()
                try:
                    inner = chunk_records(rec)
                except BadRecord as exc:
                    # Its length is sound, so the next record starts where it ends: read on.
                    skipped.append(f"skipped {exc} at byte {raw.offset}")
                    continue
                times = self._index_chunk(inner, counts, raw.offset, 9 + len(raw.body))
                compression[rec.compression or "none"] += 1
            else:
                times = []
                close_run()
                if isinstance(rec, Schema):
                    self._schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    self._channels[rec.id] = rec
                elif raw.opcode == Opcode.ATTACHMENT:
                    n_attach += 1
                elif raw.opcode == Opcode.METADATA:
                    n_meta += 1
                elif raw.opcode == Opcode.FOOTER:
                    # Only the Footer marks a finished file: a cut just after
                    # DataEnd still loses the summary section.
                    finished = True
            if times:
                n_messages += len(times)
                lo, hi = min(times), max(times)
                start_ns = lo if start_ns is None else min(start_ns, lo)
                end_ns = hi if end_ns is None else max(end_ns, hi)
        close_run()
        if not saw_header:
            problem = problem or scanner.stop_reason or "no Header record"
            raise RecordingError(f"{self.name}: an MCAP file with nothing readable in it ({problem})")
        cut = scanner.cut_chunk
        if not problem and cut is not None:
            try:
                chunk = chunk_prefix(cut.body)
            except BadRecord as exc:
                problem = f"{scanner.stop_reason}; {exc}"
            else:
                times = self._index_chunk(chunk_prefix_records(chunk), counts, cut.offset, 9 + len(cut.body), True)
                compression[chunk.compression or "none"] += 1
                if times:
                    n_messages += len(times)
                    start_ns = min(times) if start_ns is None else min(start_ns, *times)
                    end_ns = max(times) if end_ns is None else max(end_ns, *times)
                problem = (f"the last chunk (at byte {cut.offset}) was cut at byte {self.size}: "
                           f"{len(times)} messages of it readable")
        if not problem and scanner.stop_reason:
            problem = scanner.stop_reason
        if not problem and not finished:
            problem = NO_FOOTER
        problem = "; ".join([*scanner.repairs, *skipped, *([problem] if problem else [])])
        if problem:
            finished = False
        by_topic: dict[str, int] = {c.topic: 0 for c in self._channels.values()}
        for cid, n in counts.items():
            by_topic[self._channels[cid].topic] += n
        return RecordingSummary(
            start_ns=start_ns or 0,
            end_ns=end_ns or 0,
            message_count=n_messages,
            topics=self._topic_summaries(by_topic),
            chunk_count=sum(compression.values()),
            compression=dict(compression),
            indexed=False,
            finished=finished,
            attachment_count=n_attach,
            metadata_count=n_meta,
            problem=problem,
            library=library,
        )

    def _index_chunk(
        self, inner: list[Any], counts: Counter[int], offset: int, length: int, partial: bool = False
    ) -> list[int]:
        """Learn a chunk's schemas and channels, count its messages, add its block: its log times.

        A message on a channel never defined (a skipped chunk held it) is not counted; `_load` drops it too.
        """
        times = []
        for r in inner:
            if isinstance(r, Schema):
                self._schemas[r.id] = r
            elif isinstance(r, Channel):
                self._channels[r.id] = r
            elif isinstance(r, Message) and r.channel_id in self._channels:
                counts[r.channel_id] += 1
                times.append(r.log_time)
        if times:
            self._blocks.append(_Block(min(times), max(times), offset, length, partial))
        return times

    def _topic_summaries(self, counts: dict[str, int]) -> dict[str, TopicSummary]:
        out = {}
        for ch in sorted(self._channels.values(), key=lambda c: c.topic):
            schema = self._schemas.get(ch.schema_id)
            out[ch.topic] = TopicSummary(counts.get(ch.topic, 0), schema.name if schema else "", ch.message_encoding)
        return out

    # ------------------------------------------------------------ messages
    def iter_messages(
        self,
        topics: Iterable[str] | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[RawMessage]:
        """Messages with start_ns <= log_time < end_ns, in log-time order (file order on ties)."""
        wanted = set(topics) if topics is not None else None
        blocks = self._blocks
        if start_ns is not None:
            # Skip blocks that end before start_ns; a later block cannot be skipped by start alone.
            blocks = [b for b in blocks if b.end_ns >= start_ns]
        if end_ns is not None:
            blocks = blocks[: bisect.bisect_left([b.start_ns for b in blocks], end_ns)]
        heap: list[tuple[int, int, int, RawMessage]] = []
        i = 0
        while True:
            while i < len(blocks) and (not heap or blocks[i].start_ns <= heap[0][0]):
                for j, msg in enumerate(self._load(blocks[i])):
                    if wanted is not None and msg.topic not in wanted:
                        continue
                    if start_ns is not None and msg.log_time_ns < start_ns:
                        continue
                    if end_ns is not None and msg.log_time_ns >= end_ns:
                        continue
                    heapq.heappush(heap, (msg.log_time_ns, i, j, msg))
                i += 1
            if not heap:
                return
            yield heapq.heappop(heap)[3]

    def _load(self, block: _Block) -> list[RawMessage]:
        """The messages of one block; a damaged block gives what was read before the damage.

        The damage is noted once in `damage` (the index may point at a chunk
        that does not read): one bad chunk must not hide every later message.
        """
        self._stream.seek(block.offset)
        data = self._stream.read(block.length)
        out = []
        scanner = None
        try:
            if block.partial:
                raws: Iterable[RawRecord] = [RawRecord(block.offset, Opcode.CHUNK, data[9:])]
            else:
                raws = scanner = RecordScanner(io.BytesIO(data), 0, len(data), keep_cut_chunk=True)
            for raw in raws:
                if block.partial:
                    records = chunk_prefix_records(chunk_prefix(raw.body))
                elif raw.opcode == Opcode.CHUNK:
                    records = chunk_records(parse_as(Chunk, raw.opcode, raw.body))
                else:
                    records = [parse_record(raw.opcode, raw.body)]
                for rec in records:
                    if isinstance(rec, Message):
                        if rec.channel_id in self._channels or not self.summary.problem:
                            out.append(self._raw(rec))
                    elif isinstance(rec, Schema):
                        self._schemas.setdefault(rec.id, rec)
                    elif isinstance(rec, Channel):
                        self._channels.setdefault(rec.id, rec)
            if scanner is not None and scanner.stop_reason:
                raise BadRecord(scanner.stop_reason)
        except BadRecord as exc:
            note = f"skipped {exc} at byte {block.offset}"
            if note not in self.damage:
                self.damage.append(note)
        return out

    def _raw(self, m: Message) -> RawMessage:
        ch = self._channels.get(m.channel_id)
        if ch is None:
            raise RecordingError(f"{self.name}: a message on channel {m.channel_id}, never defined")
        schema = self._schemas.get(ch.schema_id)
        return RawMessage(
            ch.topic, schema.name if schema else "", ch.message_encoding,
            m.log_time, m.publish_time, m.sequence, m.data,
        )

    # ------------------------------------------------- metadata, attachments
    def _extra_records(self) -> Iterator[Any]:
        if self._extra_offsets is not None:
            for offset in self._extra_offsets:
                yield from itertools.islice(RecordScanner(self._stream, offset, self.size), 1)
        else:
            yield from RecordScanner(self._stream, len(MAGIC), self.size)

    def _scan_extras(self) -> None:
        self._metadata, self._attachments = [], []
        for raw in self._extra_records():
            try:
                if raw.opcode == Opcode.METADATA:
                    rec = parse_as(Metadata, raw.opcode, raw.body)
                    self._metadata.append((rec.name, dict(rec.metadata)))
                elif raw.opcode == Opcode.ATTACHMENT:
                    self._attachments.append(parse_as(Attachment, raw.opcode, raw.body))
                elif raw.opcode in (Opcode.DATA_END, Opcode.FOOTER):
                    break
            except BadRecord:
                break  # a damaged tail: what was read before it stands

    def metadata(self) -> list[tuple[str, dict[str, str]]]:
        """Every Metadata record as (name, key-value dict), in file order."""
        if self._metadata is None:
            self._scan_extras()
        return list(self._metadata or [])

    def attachments(self) -> list[Any]:
        """Every Attachment record (name, media_type, data, log_time), in file order."""
        if self._attachments is None:
            self._scan_extras()
        return list(self._attachments or [])


def open_recording(path: str | Path) -> Recording:
    """`Recording.open`, the name the app and the CLI use."""
    return Recording.open(path)
