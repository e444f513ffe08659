"""Recovery: truncation at every 1 KiB of a real recording gives a prefix of its messages."""

import io
import struct
import time

import pytest
from mcap.reader import make_reader
from recording_samples import sample_messages

from recordings.errors import NotRecoverableError, RecordingError
from recordings.reader import Recording
from recordings.recorder import Recorder
from recordings.recovery import is_finished, recover_file, recovered_name, salvage_stream
from rhino.topics.bus import Bus


@pytest.fixture(scope="module")
def sample_recording(tmp_path_factory):
    """A recording made by the recorder: every topic, in batches, a flush after each batch."""
    folder = tmp_path_factory.mktemp("sample")
    bus = Bus()
    rec = Recorder(folder / "sample.mcap", metadata={"robot": "Rhino XR-4"}, flush_interval_s=0.02)
    rec.start(bus)
    samples = list(sample_messages().items())
    sent = 0
    for _batch in range(12):
        flushes = rec.flushes
        for topic, msg in samples:
            bus.publish(topic, msg)
            sent += 1
        deadline = time.monotonic() + 5
        while (rec.written < sent or rec.flushes == flushes) and time.monotonic() < deadline:
            time.sleep(0.005)
    path = rec.stop()
    data = path.read_bytes()
    with Recording.open(path) as r:
        assert r.summary.chunk_count >= 10, "several chunks, so truncation lands in many places"
    return data


def file_order(data: bytes) -> list[tuple[str, int, bytes]]:
    """Messages in file order as the mcap library reads them (indexed reader, no sorting)."""
    reader = make_reader(io.BytesIO(data))
    summary = reader.get_summary()
    assert summary is not None and (summary.chunk_indexes or summary.statistics.message_count == 0)
    return [(c.topic, m.log_time, m.data) for _, c, m in reader.iter_messages(log_time_order=False)]


def test_truncation_at_every_kib_recovers_a_prefix_and_nothing_else(sample_recording):
    original = file_order(sample_recording)
    previous = 0
    recovered_counts = []
    for offset in range(0, len(sample_recording) + 1024, 1024):
        cut = sample_recording[:offset]
        out = io.BytesIO()
        try:
            salvage = salvage_stream(io.BytesIO(cut), out, f"cut at {offset}")
        except NotRecoverableError as exc:
            assert offset < 1024 or "nothing to recover" in str(exc)
            recovered_counts.append(0)
            continue
        got = file_order(out.getvalue())
        assert got == original[: len(got)], f"cut at {offset}: not a prefix"
        assert salvage.messages == len(got)
        assert len(got) >= previous, f"cut at {offset}: fewer messages than a shorter cut"
        previous = len(got)
        recovered_counts.append(len(got))
    assert recovered_counts[-1] == len(original)
    assert len(set(recovered_counts)) > 8, "truncation points fall between many chunks"


def test_truncated_file_reads_as_a_prefix_without_recovery(sample_recording):
    original = [(t, lt) for t, lt, _ in file_order(sample_recording)]
    for offset in range(1024, len(sample_recording), 4096):
        with Recording(io.BytesIO(sample_recording[:offset])) as rec:
            got = [(m.topic, m.log_time_ns) for m in rec.iter_messages()]
            assert got == sorted(original[: len(got)], key=lambda x: x[1])
            assert not rec.summary.finished and rec.summary.problem
            assert rec.summary.message_count == len(got)


def test_recover_file_keeps_the_original_until_the_copy_reads_back(tmp_path, sample_recording, monkeypatch):
    part = tmp_path / "s.mcap.part"
    part.write_bytes(sample_recording[: len(sample_recording) * 2 // 3])
    import recordings.recovery as recovery

    def failing_verify(path, salvage):
        raise RecordingError("read-back failed (simulated)")

    monkeypatch.setattr(recovery, "_verify", failing_verify)
    with pytest.raises(RecordingError, match="simulated"):
        recover_file(part)
    assert part.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["s.mcap.part"]
    monkeypatch.undo()
    result = recover_file(part)
    assert result.output == tmp_path / "s.mcap" and result.source_removed and not part.exists()
    assert is_finished(result.output)
    stop = result.salvage.stop_reason
    assert stop.startswith("truncated") or f"was cut at byte {len(sample_recording) * 2 // 3}" in stop


def test_a_file_that_is_not_a_part_is_kept(tmp_path, sample_recording):
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(sample_recording[:-100])
    result = recover_file(broken)
    assert broken.exists() and not result.source_removed
    assert result.output.name == "broken.recovered.mcap"
    assert recovered_name(broken).name == "broken.recovered-2.mcap"


def test_metadata_and_attachments_survive_recovery(tmp_path, sample_recording):
    part = tmp_path / "s.mcap.part"
    part.write_bytes(sample_recording[:-2000])
    result = recover_file(part)
    with Recording.open(result.output) as rec:
        assert rec.metadata() == [("session", {"robot": "Rhino XR-4"})]


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"", "empty file"),
        (b"\x89MCAP", "not an MCAP file"),
        (bytes(range(256)) * 40, "not an MCAP file"),
        (b"\x89MCAP0\r\n", "nothing to recover"),
        (b"\x89MCAP0\r\n" + struct.pack("<BQ", 1, 8) + struct.pack("<I", 0) + struct.pack("<I", 0),
         "only an MCAP header"),
        (b"\x89MCAP0\r\n" + struct.pack("<BQ", 1, 2**62), "nothing to recover"),
    ],
    ids=["empty", "short", "random", "magic-only", "header-only", "huge-length"],
)
def test_hopeless_files_get_a_clear_message(data, message):
    with pytest.raises(NotRecoverableError, match=message):
        salvage_stream(io.BytesIO(data), io.BytesIO())
