"""The reader on any valid MCAP (other writers' layouts) and on broken files."""

import io
import os
import struct

import pytest
from mcap.writer import CompressionType, IndexType, Writer

from recordings.errors import RecordingError
from recordings.reader import Recording

LAYOUTS = {
    "zstd": dict(compression=CompressionType.ZSTD),
    "lz4": dict(compression=CompressionType.LZ4),
    "uncompressed": dict(compression=CompressionType.NONE),
    "no-chunks": dict(use_chunking=False),
    "no-index": dict(index_types=IndexType.NONE, use_summary_offsets=False),
    "no-summary": dict(
        index_types=IndexType.NONE, repeat_channels=False, repeat_schemas=False,
        use_statistics=False, use_summary_offsets=False,
    ),
    "no-chunks-no-summary": dict(
        use_chunking=False, index_types=IndexType.NONE, repeat_channels=False,
        repeat_schemas=False, use_statistics=False, use_summary_offsets=False,
    ),
}

# log times deliberately out of order in the file: readers must sort them
TIMES = [5, 1, 3, 2, 4, 9, 7, 8, 6, 10]


def other_writer_file(chunk_size=64, **options) -> bytes:
    buf = io.BytesIO()
    w = Writer(buf, chunk_size=chunk_size, **options)
    w.start(profile="ros1", library="someone-else 2.0")
    proto = w.register_schema("pkg.Point", "protobuf", b"\x01\x02")
    a = w.register_channel("/a", "protobuf", proto)
    b = w.register_channel("/b", "json", 0)  # a channel without schema
    w.add_metadata("m", {"k": "v"})
    for i, t in enumerate(TIMES):
        ch = a if i % 2 == 0 else b
        w.add_message(ch, t * 1_000_000_000, b'{"i": %d}' % i, t, sequence=i)
    w.finish()
    return buf.getvalue()


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_any_valid_layout_reads_in_log_time_order(layout):
    data = other_writer_file(**LAYOUTS[layout])
    rec = Recording(io.BytesIO(data), name=layout)
    s = rec.summary
    assert s.message_count == len(TIMES) and s.finished and not s.problem
    assert s.topics["/a"].count == 5 and s.topics["/a"].schema_name == "pkg.Point"
    assert s.topics["/b"].count == 5 and s.topics["/b"].schema_name == ""
    assert s.duration_s == pytest.approx(9.0)
    assert s.library == "someone-else 2.0"
    got = [m.log_time_ns // 1_000_000_000 for m in rec.iter_messages()]
    assert got == sorted(TIMES)
    by_time = sorted(range(1, len(TIMES), 2), key=lambda i: TIMES[i])
    assert [m.sequence for m in rec.iter_messages(topics=["/b"])] == by_time
    assert [m.log_time_ns // 10**9 for m in rec.iter_messages(start_ns=6 * 10**9)] == [6, 7, 8, 9, 10]
    assert [m.log_time_ns // 10**9 for m in rec.iter_messages(start_ns=3 * 10**9, end_ns=5 * 10**9)] == [3, 4]
    assert rec.metadata() == [("m", {"k": "v"})]


def test_summary_reports_compression_and_chunks():
    for name, expected in (("zstd", "zstd"), ("lz4", "lz4"), ("uncompressed", "none")):
        s = Recording(io.BytesIO(other_writer_file(**LAYOUTS[name]))).summary
        assert set(s.compression) == {expected} and s.chunk_count == sum(s.compression.values()) > 1
    s = Recording(io.BytesIO(other_writer_file(**LAYOUTS["no-chunks"]))).summary
    assert s.chunk_count == 0 and s.compression == {}


def test_indexed_file_is_opened_from_its_summary_alone():
    """Opening an indexed file must not read the data section (that is what keeps it fast)."""
    data = other_writer_file(compression=CompressionType.ZSTD)

    class Counting(io.BytesIO):
        read_bytes = 0

        def read(self, n=-1):
            out = super().read(n)
            Counting.read_bytes += len(out)
            return out

    rec = Recording(Counting(data))
    assert rec.summary.indexed
    assert Counting.read_bytes < len(data) / 2


def mcap_header() -> bytes:
    body = struct.pack("<I", 0) + struct.pack("<I", 3) + b"lib"
    return b"\x89MCAP0\r\n" + struct.pack("<BQ", 1, len(body)) + body


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"", "empty file"),
        (b"\x89MC", "not an MCAP file"),
        (os.urandom(5000), "not an MCAP file"),
        (b"\x89MCAP0\r\n", "nothing readable"),
        (b"\x89MCAP0\r\n" + struct.pack("<BQ", 1, 2**63), "nothing readable"),
        (b"\x89MCAP0\r\n" + struct.pack("<BQ", 3, 4) + b"abcd", "not a Header"),
    ],
    ids=["empty", "short", "random", "magic-only", "huge-header", "no-header"],
)
def test_broken_files_give_a_clear_message(data, message):
    with pytest.raises(RecordingError, match=message):
        Recording(io.BytesIO(data), name="f.mcap")


def test_header_only_file_is_an_empty_unfinished_recording():
    s = Recording(io.BytesIO(mcap_header())).summary
    assert s.message_count == 0 and not s.finished and s.topics == {}


def test_magic_then_random_bytes_is_reported_not_raised():
    data = mcap_header() + os.urandom(20000)
    s = Recording(io.BytesIO(data)).summary  # whatever the bytes, no MemoryError, no hang
    assert not s.finished and s.problem


def test_record_claiming_more_than_the_file_is_truncation():
    data = mcap_header() + struct.pack("<BQ", 6, 2**40) + b"x" * 100
    s = Recording(io.BytesIO(data)).summary
    assert "truncated CHUNK record" in s.problem and s.message_count == 0


def test_corrupted_chunk_stops_the_scan_with_the_reason():
    data = bytearray(other_writer_file(compression=CompressionType.NONE, index_types=IndexType.NONE,
                                       use_summary_offsets=False))
    # Damage the payload of the second message of the first chunk: the chunk CRC catches it.
    at = data.find(b'{"i": 1}')
    data[at + 6] ^= 0xFF
    rec = Recording(io.BytesIO(bytes(data)))
    assert "CRC" in rec.summary.problem and rec.summary.message_count < len(TIMES)


def test_chunk_claiming_a_huge_uncompressed_size_is_refused():
    from mcap.data_stream import RecordBuilder
    from mcap.records import Chunk

    rb = RecordBuilder()
    Chunk(compression="zstd", data=b"\x28\xb5\x2f\xfd" + b"\x00" * 20, message_start_time=0,
          message_end_time=0, uncompressed_crc=0, uncompressed_size=2**50).write(rb)
    s = Recording(io.BytesIO(mcap_header() + rb.end())).summary
    assert "claims" in s.problem


def test_a_damaged_indexed_file_falls_back_to_a_scan():
    data = bytearray(other_writer_file(compression=CompressionType.ZSTD))
    data[-20] ^= 0xFF  # inside the footer: the summary cannot be trusted
    rec = Recording(io.BytesIO(bytes(data)))
    assert not rec.summary.indexed and rec.summary.message_count == len(TIMES)


def test_open_names_a_missing_file_and_a_folder(tmp_path):
    with pytest.raises(RecordingError, match="none.mcap: cannot read the recording: No such file or directory"):
        Recording.open(tmp_path / "none.mcap")
    with pytest.raises(RecordingError, match="a folder, not a file"):
        Recording.open(tmp_path)


def test_magic_followed_by_random_bytes_is_named():
    data = b"\x89MCAP0\r\n" + b"\x6e" + os.urandom(3000)
    with pytest.raises(RecordingError, match="damaged from the start.*not a Header"):
        Recording(io.BytesIO(data), name="r.mcap")
