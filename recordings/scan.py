"""Reading MCAP records defensively: never trust a length field.

Every record is `opcode (1 byte) | length (8 bytes LE) | body`. A length
that runs past the end of the file (truncation) or a body that does not
parse (damage) ends the scan with a reason instead of an exception, and no
allocation is ever larger than the file itself, so a bad file cannot cause
a MemoryError or a hang. The parsing of each body is the mcap library's.

>>> import io
>>> s = RecordScanner(io.BytesIO(MAGIC + b"\\x01"), start=8, end=9)
>>> list(s), s.stop_reason
([], 'truncated record header at byte 8')
"""

from __future__ import annotations

import io
import os
import struct
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import IO, Any, TypeVar

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Message,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from recordings.errors import RecordingError

MAGIC = b"\x89MCAP0\r\n"
RECORD_HEADER = 9
FOOTER_RECORD = RECORD_HEADER + 8 + 8 + 4
# A chunk that claims more than this is damage, not data: refuse before allocating.
MAX_CHUNK_UNCOMPRESSED = 1 << 30

# Each opcode's reader (a Message's needs its length too: parse_record reads those).
_PARSERS: dict[int, Callable[[ReadDataStream], McapRecord]] = {
    Opcode.HEADER: Header.read,
    Opcode.FOOTER: Footer.read,
    Opcode.SCHEMA: Schema.read,
    Opcode.CHANNEL: Channel.read,
    Opcode.CHUNK: Chunk.read,
    Opcode.MESSAGE_INDEX: MessageIndex.read,
    Opcode.CHUNK_INDEX: ChunkIndex.read,
    Opcode.ATTACHMENT: Attachment.read,
    Opcode.ATTACHMENT_INDEX: AttachmentIndex.read,
    Opcode.STATISTICS: Statistics.read,
    Opcode.METADATA: Metadata.read,
    Opcode.METADATA_INDEX: MetadataIndex.read,
    Opcode.SUMMARY_OFFSET: SummaryOffset.read,
    Opcode.DATA_END: DataEnd.read,
}


R = TypeVar("R", bound=McapRecord)


class BadRecord(RecordingError):
    """A record body that does not parse."""


def parse_record(opcode: int, body: bytes) -> McapRecord | None:
    """The mcap record object for `body`, None for an unknown opcode (skipped, per the spec)."""
    if opcode != Opcode.MESSAGE and opcode not in _PARSERS:
        return None
    stream = ReadDataStream(io.BytesIO(body))
    try:
        if opcode == Opcode.MESSAGE:
            record = Message.read(stream, len(body))
        else:
            record = _PARSERS[opcode](stream)
    except Exception as exc:  # the library raises EndOfFile, struct.error, UnicodeError...
        detail = "its fields run past its end" if type(exc).__name__ in ("EndOfFile", "error") else str(exc)
        raise BadRecord(f"a damaged {Opcode(opcode).name} record ({detail})") from None
    if stream.count > len(body):
        raise BadRecord(f"a damaged {Opcode(opcode).name} record (fields overrun its length)")
    return record


def parse_as(kind: type[R], opcode: int, body: bytes) -> R:
    """`parse_record` where the caller has checked the opcode is `kind`'s: typed as a `kind`."""
    record = parse_record(opcode, body)
    if not isinstance(record, kind):
        raise BadRecord(f"a {opname(opcode)} record is not a {kind.__name__}")
    return record


@dataclass(frozen=True)
class RawRecord:
    offset: int
    opcode: int
    body: bytes


class RecordScanner:
    """Iterate the records of `stream` between byte offsets `start` and `end`.

    Stops at the end, at a Footer (which it yields), at a record that
    does not fit, or at a body that does not parse; `stop_reason` and
    `stop_offset` tell which and where ("" for a clean end). With
    `keep_cut_chunk`, a Chunk record cut by `end` is kept in `cut_chunk`
    (offset, opcode and the body bytes there are) for `chunk_prefix`; and a
    Chunk whose length field runs past `end` while its own fields (records
    length) end inside the file is read by those fields (noted in `repairs`),
    so that a damaged length does not hide the rest of the file.
    """

    def __init__(self, stream: IO[bytes], start: int, end: int, *, keep_cut_chunk: bool = False) -> None:
        self.stream = stream
        self.keep_cut_chunk = keep_cut_chunk
        self.start = start
        self.end = end
        self.stop_reason = ""
        self.stop_offset = start
        self.saw_footer = False
        # A Chunk record whose length runs past `end`: what of its body there is.
        self.cut_chunk: RawRecord | None = None
        self.repairs: list[str] = []  # chunk lengths taken from the chunk's fields instead

    def __iter__(self) -> Iterator[RawRecord]:
        pos = self.start
        self.stream.seek(pos)
        while pos < self.end:
            head = self.stream.read(RECORD_HEADER) if self.end - pos >= RECORD_HEADER else b""
            if len(head) < RECORD_HEADER:
                self.stop_reason = f"truncated record header at byte {pos}"
                break
            opcode, length = struct.unpack("<BQ", head)
            left = self.end - pos - RECORD_HEADER
            if length > left and opcode == Opcode.CHUNK and self.keep_cut_chunk:
                real = _chunk_length_from_fields(self.stream, left)
                if real is not None:  # a damaged length: the chunk's own fields say where it ends
                    self.repairs.append(
                        f"the CHUNK record at byte {pos} claims {length} bytes but its fields say {real}: "
                        f"read on from byte {pos + RECORD_HEADER + real}"
                    )
                    length = real
                self.stream.seek(pos + RECORD_HEADER)
            if length > left:
                self.stop_reason = (
                    f"truncated {opname(opcode)} record at byte {pos} "
                    f"(needs {length} bytes, {self.end - pos - RECORD_HEADER} left)"
                )
                if opcode == Opcode.CHUNK and self.keep_cut_chunk:  # never more than the file holds
                    self.cut_chunk = RawRecord(pos, opcode, self.stream.read(self.end - pos - RECORD_HEADER))
                break
            body = self.stream.read(length)
            if len(body) < length:
                self.stop_reason = f"short read at byte {pos}"
                break
            self.stop_offset = pos
            yield RawRecord(pos, opcode, body)
            pos += RECORD_HEADER + length
            self.stop_offset = pos
            if opcode == Opcode.FOOTER:
                self.saw_footer = True
                break
        self.stop_offset = min(pos, self.end)


def _chunk_length_from_fields(stream: IO[bytes], left: int) -> int | None:
    """The body length a Chunk's own fields give (stream at its body), None if that runs past `left`."""
    fixed = stream.read(min(left, _CHUNK_FIXED.size))
    if len(fixed) < _CHUNK_FIXED.size:
        return None
    name_len = _CHUNK_FIXED.unpack(fixed)[4]
    if _CHUNK_FIXED.size + name_len + 8 > left:
        return None
    stream.seek(name_len, os.SEEK_CUR)
    (records_len,) = struct.unpack("<Q", stream.read(8))
    real = _CHUNK_FIXED.size + name_len + 8 + records_len
    return real if real <= left else None


def opname(opcode: int) -> str:
    try:
        return Opcode(opcode).name
    except ValueError:
        return f"unknown (opcode 0x{opcode:02x})"


def chunk_data(chunk: Chunk, validate_crc: bool = True) -> bytes:
    """The chunk's records, decompressed and CRC-checked (raises BadRecord)."""
    if chunk.uncompressed_size > MAX_CHUNK_UNCOMPRESSED:
        raise BadRecord(f"a chunk claims {chunk.uncompressed_size} bytes uncompressed")
    try:
        if chunk.compression == "":
            data = chunk.data
        elif chunk.compression == "zstd":
            import zstandard

            data = zstandard.ZstdDecompressor().decompress(
                chunk.data, max_output_size=max(chunk.uncompressed_size, 1)
            )
        elif chunk.compression == "lz4":
            import lz4.frame

            # Bounded by the size the chunk claims, whatever the frame header says.
            data = lz4.frame.LZ4FrameDecompressor().decompress(
                chunk.data, max_length=max(chunk.uncompressed_size, 1)
            )
        else:
            raise RecordingError(f"chunks compressed with {chunk.compression!r} are not supported")
    except RecordingError:
        raise
    except Exception as exc:  # zstd.ZstdError, lz4's RuntimeError, ...
        raise BadRecord(f"a {chunk.compression} chunk that does not decompress ({exc})") from None
    if len(data) != chunk.uncompressed_size:
        raise BadRecord(f"a chunk of {len(data)} bytes that claims {chunk.uncompressed_size}")
    if validate_crc and chunk.uncompressed_crc != 0 and zlib.crc32(data) != chunk.uncompressed_crc:
        raise BadRecord("a chunk whose CRC does not match")
    return data


def chunk_records(chunk: Chunk, validate_crc: bool = True) -> list[Any]:
    """The Schema, Channel and Message records inside a chunk, in order."""
    data = chunk_data(chunk, validate_crc)
    inner = RecordScanner(io.BytesIO(data), 0, len(data))
    out = []
    for raw in inner:
        if raw.opcode in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE):
            out.append(parse_record(raw.opcode, raw.body))
    if inner.stop_reason:
        raise BadRecord(f"a chunk with a damaged record inside ({inner.stop_reason})")
    return out


_CHUNK_FIXED = struct.Struct("<QQQII")  # start, end, uncompressed size, crc, compression length


def chunk_prefix(body: bytes) -> Chunk:
    """The Chunk of a cut record body: its fixed fields, and `data` = what is left of its records.

    Raises BadRecord if the cut falls inside the fixed fields.

    >>> body = struct.pack("<QQQII", 1, 2, 10, 0, 0) + struct.pack("<Q", 10) + b"abc"
    >>> c = chunk_prefix(body); (c.uncompressed_size, c.compression, c.data)
    (10, '', b'abc')
    """
    if len(body) < _CHUNK_FIXED.size:
        raise BadRecord("a cut CHUNK record (the cut is inside its header fields)")
    start_ns, end_ns, size, crc, name_len = _CHUNK_FIXED.unpack_from(body)
    at = _CHUNK_FIXED.size + name_len
    if len(body) < at + 8:
        raise BadRecord("a cut CHUNK record (the cut is inside its header fields)")
    try:
        compression = body[_CHUNK_FIXED.size : at].decode()
    except UnicodeError:
        raise BadRecord("a damaged CHUNK record (its compression name is not text)") from None
    (records_len,) = struct.unpack_from("<Q", body, at)
    return Chunk(compression, body[at + 8 : at + 8 + records_len], end_ns, start_ns, crc, size)


def decompress_prefix(chunk: Chunk) -> bytes:
    """What the chunk's compressed bytes decode to, however few there are (at most its claimed size).

    zstd and lz4 decode a cut frame block by block, so the blocks before the
    cut come out whole; a decoding error ends the output where it happens.
    """
    limit = min(chunk.uncompressed_size, MAX_CHUNK_UNCOMPRESSED)
    if chunk.compression == "":
        return chunk.data[:limit]
    out = bytearray()
    try:
        if chunk.compression == "zstd":
            import zstandard

            reader = zstandard.ZstdDecompressor().stream_reader(io.BytesIO(chunk.data))
            while len(out) < limit:
                piece = reader.read(min(1 << 16, limit - len(out)))
                if not piece:
                    break
                out += piece
        elif chunk.compression == "lz4":
            import lz4.frame

            out += lz4.frame.LZ4FrameDecompressor().decompress(chunk.data, max_length=max(limit, 1))
        else:
            raise RecordingError(f"chunks compressed with {chunk.compression!r} are not supported")
    except RecordingError:
        raise
    except Exception:  # noqa: S110 - the output so far is what the prefix holds
        pass
    return bytes(out[:limit])


def chunk_prefix_records(chunk: Chunk) -> list[Any]:
    """The Schema, Channel and Message records that decode whole from a cut chunk, in order.

    A prefix has no CRC to check against: what decodes is taken as it is.
    """
    data = decompress_prefix(chunk)
    out = []
    for raw in RecordScanner(io.BytesIO(data), 0, len(data)):
        if raw.opcode in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE):
            try:
                out.append(parse_record(raw.opcode, raw.body))
            except BadRecord:
                break
    return out


def check_magic(stream: IO[bytes], size: int, name: str) -> None:
    """Raise a RecordingError that says what the file is if it does not start like MCAP."""
    if size == 0:
        raise RecordingError(f"{name}: empty file (0 bytes), not a recording")
    stream.seek(0)
    head = stream.read(len(MAGIC) + 1)
    if head[: len(MAGIC)] != MAGIC:
        raise RecordingError(
            f"{name}: not an MCAP file ({size} bytes; it does not start with the MCAP magic)"
        )
    if len(head) > len(MAGIC) and head[len(MAGIC)] != Opcode.HEADER:
        raise RecordingError(
            f"{name}: damaged from the start: the MCAP magic is followed by "
            f"{opname(head[len(MAGIC)])}, not a Header record"
        )
