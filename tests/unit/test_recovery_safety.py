"""Recovery loses nothing: no file overwritten, no source removed unless its copy is whole; cut chunks give their messages."""

import errno
import io
import os
import struct
import threading

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from recording_samples import sample_messages

from app.cli import main
from recordings.errors import RecordingError
from recordings.reader import Recording
from recordings.recorder import Recorder
from recordings.recovery import recover_file, recover_folder, salvage_stream
from rhino.topics.bus import JOINT_STATES, Bus
from rhino.topics.messages import JointStates


def big_chunk_recording(folder, batches=200) -> bytes:
    """A recorder's file never flushed mid-way: chunks of ~40 KB compressed, as a long session makes."""
    bus = Bus()
    rec = Recorder(folder / "big.mcap", metadata={"robot": "Rhino XR-4"}, flush_interval_s=1e9, clock_s=lambda: 0.0)
    rec.start(bus)
    samples = [(t, m) for t, m in sample_messages().items() if t != "/camera/image/compressed"]
    for _ in range(batches):
        for topic, msg in samples:
            bus.publish(topic, msg)
    return rec.stop().read_bytes()


def file_order(data: bytes) -> list[tuple[str, int, bytes]]:
    reader = make_reader(io.BytesIO(data))
    return [(c.topic, m.log_time, m.data) for _, c, m in reader.iter_messages(log_time_order=False)]


@pytest.fixture(scope="module")
def big(tmp_path_factory) -> bytes:
    return big_chunk_recording(tmp_path_factory.mktemp("big"))


@pytest.fixture
def part(tmp_path, big):
    """A crashed session's file: its last chunk cut in the middle."""
    p = tmp_path / "s.mcap.part"
    p.write_bytes(big[: len(big) * 2 // 3])
    return p


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


# ------------------------------------------------------------------ cut chunks
def test_a_cut_chunk_gives_its_whole_messages_growing_with_the_cut(big):
    original = file_order(big)
    with Recording(io.BytesIO(big)) as rec:
        first = rec._blocks[0]
    first_end = first.offset + first.length
    assert first.length > 20_000, "the first chunk is large, so cuts fall inside it"
    offsets = [*range(first.offset + 100, first_end, 3000), *range(first_end, len(big), 12_000), len(big)]
    counts = []
    for offset in offsets:
        out = io.BytesIO()
        try:
            salvage = salvage_stream(io.BytesIO(big[:offset]), out, "cut")
        except RecordingError:
            counts.append(0)
            continue
        got = file_order(out.getvalue())
        assert got == original[: len(got)], f"cut at {offset}: not the first messages of the original"
        counts.append(len(got))
        if offset < first_end:
            assert f"was cut at byte {offset}" in salvage.stop_reason and "CRC" in salvage.stop_reason
        with Recording(io.BytesIO(big[:offset])) as rec:  # info and cat read the same messages
            assert rec.summary.message_count == len(got) == sum(1 for _ in rec.iter_messages())
    assert counts == sorted(counts), "more of the file never gives fewer messages"
    inside_first = [n for o, n in zip(offsets, counts, strict=True) if o < first_end]
    assert len(set(inside_first)) > 3, "the messages of the cut first chunk are recovered"
    assert counts[-1] == len(original)


@pytest.mark.parametrize("compression", [CompressionType.LZ4, CompressionType.NONE])
def test_cut_lz4_and_uncompressed_chunks_give_their_messages(compression):
    buf = io.BytesIO()
    w = Writer(buf, compression=compression, chunk_size=1 << 22)
    w.start()
    cid = w.register_channel("/a", "json", w.register_schema("s", "jsonschema", b"{}"))
    for i in range(6000):
        w.add_message(cid, i, b'{"i": %d, "pad": "%s"}' % (i, os.urandom(6).hex().encode()), i)
    w.finish()
    data = buf.getvalue()
    with Recording(io.BytesIO(data)) as rec:
        (chunk,) = rec._blocks
    cuts = range(70_000, chunk.offset + chunk.length, 20_000)
    counts = [salvage_stream(io.BytesIO(data[:cut]), io.BytesIO()).messages for cut in cuts]
    assert counts == sorted(counts) and counts[0] > 0 and len(set(counts)) > 2
    assert counts[-1] < 6000, "all cuts fall inside the one chunk"


def test_a_cut_inside_the_chunk_header_fields_is_no_error(big):
    with Recording(io.BytesIO(big)) as rec:
        first = rec._blocks[0]
    for extra, why in ((3, "truncated record header"), (9 + 10, "header fields"), (9 + 30, "header fields")):
        salvage = salvage_stream(io.BytesIO(big[: first.offset + extra]), io.BytesIO())
        assert salvage.messages == 0 and salvage.metadata == 1 and why in salvage.stop_reason


def test_a_damaged_chunk_in_the_middle_is_skipped_and_the_rest_recovered(tmp_path):
    buf = io.BytesIO()
    w = Writer(buf, compression=CompressionType.ZSTD, chunk_size=2000)
    w.start()
    cid = w.register_channel("/a", "json", w.register_schema("s", "jsonschema", b"{}"))
    for i in range(300):
        w.add_message(cid, i, b'{"i": %d}' % i, i)
    w.finish()
    data = bytearray(buf.getvalue())
    with Recording(io.BytesIO(bytes(data))) as rec:
        middle = rec._blocks[len(rec._blocks) // 2]
    data[middle.offset + middle.length - 5] ^= 0xFF  # inside its compressed records
    part = tmp_path / "d.mcap.part"
    part.write_bytes(bytes(data[: len(data) - 200]))  # and the summary is gone
    result = recover_file(part)
    s = result.salvage
    assert 250 < s.messages < 300 and s.skipped and "skipped" in result.describe()
    assert part.exists() and not result.source_removed and "damaged parts were skipped" in result.kept_because
    with Recording.open(result.output) as rec:
        times = [m.log_time_ns for m in rec.iter_messages()]
    assert times[-1] == 299, "the chunks after the damaged one are recovered"
    with Recording.open(part) as rec:  # and info / cat read past it too
        assert "skipped" in rec.summary.problem and rec.summary.message_count == s.messages


def test_a_chunk_message_on_a_channel_never_defined_is_not_a_traceback():
    buf = io.BytesIO()
    w = Writer(buf, compression=CompressionType.NONE)
    w.start()
    cid = w.register_channel("/a", "json", w.register_schema("s", "jsonschema", b"{}"))
    w.add_message(cid, 1, b"{}", 1)
    w.finish()
    data = buf.getvalue()
    bad = data.replace(struct.pack("<H", cid) + struct.pack("<I", 0) + struct.pack("<Q", 1), struct.pack("<H", 77) + struct.pack("<I", 0) + struct.pack("<Q", 1), 1)
    assert bad != data
    try:
        with Recording(io.BytesIO(bad[:-100])) as rec:
            list(rec.iter_messages())
    except RecordingError as exc:
        assert "never defined" in str(exc)


# ------------------------------------------------------------------ the output
@pytest.mark.parametrize("how", ["same", "symlink", "hardlink"])
def test_recover_onto_its_own_source_is_refused(capsys, part, how):
    before = part.read_bytes()
    target = part
    if how == "symlink":
        target = part.with_name("link.mcap")
        target.symlink_to(part.name)
    elif how == "hardlink":
        target = part.with_name("hard.mcap")
        os.link(part, target)
    code, out, err = run(capsys, "recover", part, "-o", target, "--force")
    assert code == 2 and "is the file being recovered" in err
    assert part.read_bytes() == before


def test_recover_onto_an_existing_file_needs_force(capsys, part, tmp_path):
    other = tmp_path / "keep.mcap"
    other.write_bytes(b"precious")
    code, out, err = run(capsys, "recover", part, "-o", other)
    assert code == 2 and "exists already" in err and "--force" in err
    assert other.read_bytes() == b"precious" and part.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.mcap", "s.mcap.part"], "no temporary file left"
    code, out, err = run(capsys, "recover", part, "-o", other, "--force")
    assert code == 0 and other.read_bytes().startswith(b"\x89MCAP")
    assert "removed s.mcap.part" in out and not part.exists()


def test_the_default_name_never_replaces_a_file(capsys, part, tmp_path):
    (tmp_path / "s.mcap").write_bytes(b"another session")
    code, out, _ = run(capsys, "recover", part)
    assert code == 0 and "s.recovered.mcap" in out
    assert (tmp_path / "s.mcap").read_bytes() == b"another session"


@pytest.mark.parametrize("kind", ["directory", "fifo", "device", "no-folder"])
def test_recover_into_a_directory_a_fifo_or_a_device_is_refused(capsys, part, tmp_path, kind):
    if kind == "directory":
        target, message = tmp_path, "is a folder, not a file"
    elif kind == "fifo":
        target, message = tmp_path / "pipe", "is a named pipe (FIFO), not a file"
        os.mkfifo(target)
    elif kind == "device":
        target, message = "/dev/null", "is a character device, not a file"
    else:
        target, message = tmp_path / "nowhere" / "x.mcap", "no such folder"
    code, out, err = run(capsys, "recover", part, "-o", target, "--force")
    assert code == 2 and message in err and part.exists()


def test_a_full_disk_keeps_the_source_and_leaves_no_half_file(capsys, part, tmp_path, monkeypatch):
    import recordings.recovery as recovery

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(recovery.os, "fsync", full)
    code, out, err = run(capsys, "recover", part)
    assert code == 2 and "No space left on device" in err and "s.mcap.part is kept" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.mcap.part"]


def test_a_read_only_folder_is_a_clear_message(capsys, part, tmp_path, monkeypatch):
    import builtins

    real_open = builtins.open

    def refusing(path, mode="r", *a, **k):
        if "x" in mode:
            raise PermissionError(errno.EACCES, "Permission denied")
        return real_open(path, mode, *a, **k)

    monkeypatch.setattr(builtins, "open", refusing)
    code, out, err = run(capsys, "recover", part)
    assert code == 2 and "Permission denied" in err and part.exists()


# ------------------------------------------------------------------ the source
def test_the_text_output_says_whether_the_source_was_removed(capsys, part):
    code, out, _ = run(capsys, "recover", part)
    assert code == 0 and "removed s.mcap.part: the new file holds every message" in out


def test_a_recovery_of_no_message_keeps_the_source(tmp_path):
    part = tmp_path / "crashed.mcap.part"
    rec = Recorder(tmp_path / "m.mcap", metadata={"robot": "x"})
    rec.start()
    part.write_bytes(rec.part_path.read_bytes())  # header and metadata, then the crash
    rec.stop()
    result = recover_file(part)
    assert result.salvage.messages == 0 and part.exists() and not result.source_removed
    assert "no message was recovered" in result.describe()


def test_fewer_messages_than_the_source_holds_keeps_it(part, monkeypatch):
    import recordings.recovery as recovery

    monkeypatch.setattr(recovery, "_readable_messages", lambda src: 10**9)
    result = recover_file(part)
    assert part.exists() and not result.source_removed and "fewer than" in result.kept_because


def test_automatic_recovery_keeps_what_it_cannot_fully_recover(tmp_path):
    rec = Recorder(tmp_path / "m.mcap", metadata={"robot": "x"})
    rec.start()
    empty_part = tmp_path / "old.mcap.part"
    empty_part.write_bytes(rec.part_path.read_bytes())
    rec.stop()
    results, problems = recover_folder(tmp_path)
    assert [r.source_removed for r in results] == [False] and not problems
    assert (tmp_path / "old.mcap.part.kept").exists() and not empty_part.exists()
    assert "next start leaves it alone" in results[0].describe()
    assert recover_folder(tmp_path) == ([], []), "a kept file is not recovered again at every start"


def test_a_live_recording_is_neither_recovered_nor_replayed(capsys, tmp_path, monkeypatch):
    bus = Bus()
    rec = Recorder(tmp_path / "live.mcap")
    rec.start(bus)
    bus.publish(JOINT_STATES, JointStates.from_angles_deg([0, 90, -90, 0, 0]))
    try:
        live = rec.part_path
        code, out, err = run(capsys, "recover", live)
        assert code == 2 and "still writing it" in err
        code, out, _ = run(capsys, "info", live)
        assert code == 0 and "being recorded by a running session" in out
        monkeypatch.setattr("app.cli.app_cmd.run_app", lambda *a, **k: pytest.fail("the app was opened"))
        code, out, err = run(capsys, "replay", live)
        assert code == 2 and "still recording it" in err
        code, out, err = run(capsys, "cat", live)
        assert code == 0 and "on disk so far" in err
    finally:
        rec.stop()


# ------------------------------------------------------------------ replay
def test_replay_refuses_a_header_only_or_unfinished_file_and_opens_no_app(capsys, tmp_path, part, monkeypatch):
    monkeypatch.setattr("app.cli.app_cmd.run_app", lambda *a, **k: pytest.fail("the app was opened"))
    empty = tmp_path / "e.mcap"
    w = Writer(str(empty))
    w.start()
    w.finish()
    code, out, err = run(capsys, "replay", empty)
    assert code == 2 and "holds no messages (only an MCAP header); nothing to replay" in err
    code, out, err = run(capsys, "replay", part)
    assert code == 2 and "unfinished recording" in err and f"rhino-lab recover {part}" in err


# ------------------------------------------------------------------ not files
def not_files(tmp_path):
    fifo = tmp_path / "pipe.mcap"
    os.mkfifo(fifo)
    return [(fifo, "a named pipe (FIFO), not a file (expected an MCAP recording)"),
            (tmp_path, "a folder, not a file (expected an MCAP recording)"),
            ("/dev/null", "a character device, not a file (expected an MCAP recording)")]


@pytest.mark.parametrize("command", ["info", "cat", "recover", "replay"])
def test_a_fifo_a_directory_or_a_device_is_refused_at_once(capsys, tmp_path, command, monkeypatch):
    monkeypatch.setattr("app.cli.app_cmd.run_app", lambda *a, **k: pytest.fail("the app was opened"))
    for path, message in not_files(tmp_path):
        result = {}
        t = threading.Thread(target=lambda p=path, r=result: r.update(code=main([command, str(p)])), daemon=True)
        t.start()
        t.join(timeout=10)
        assert not t.is_alive(), f"{command} {path} blocks"
        _, err = capsys.readouterr()
        assert result["code"] == 2 and message in err and "empty" not in err


# ------------------------------------------------------------------ damaged lengths and chunks
def chunked(n=300, chunk_size=2000) -> bytes:
    buf = io.BytesIO()
    w = Writer(buf, compression=CompressionType.ZSTD, chunk_size=chunk_size)
    w.start()
    cid = w.register_channel("/a", "json", w.register_schema("s", "jsonschema", b"{}"))
    for i in range(n):
        w.add_message(cid, i, b'{"i": %d}' % i, i)
    w.finish()
    return buf.getvalue()


def test_a_huge_chunk_length_does_not_hide_the_rest_of_the_file(capsys, tmp_path):
    data = bytearray(chunked())
    with Recording(io.BytesIO(bytes(data))) as rec:
        first = rec._blocks[0]
    struct.pack_into("<Q", data, first.offset + 1, 2**62)
    indexed = tmp_path / "i.mcap"
    indexed.write_bytes(bytes(data))
    code, out, _ = run(capsys, "cat", indexed)
    assert code == 0 and len(out.splitlines()) == 300
    part = tmp_path / "u.mcap.part"
    part.write_bytes(bytes(data[:-200]))
    result = recover_file(part)
    assert result.salvage.messages == 300 and "claims 4611686018427387904 bytes" in result.describe()
    assert part.exists() and "repaired" in result.kept_because


def test_cat_reads_past_a_damaged_chunk_of_an_indexed_file_and_says_so(capsys, tmp_path):
    data = bytearray(chunked())
    with Recording(io.BytesIO(bytes(data))) as rec:
        middle = rec._blocks[len(rec._blocks) // 2]
    data[middle.offset + middle.length - 5] ^= 0xFF
    path = tmp_path / "d.mcap"
    path.write_bytes(bytes(data))
    code, out, err = run(capsys, "cat", path)
    lines = out.splitlines()
    assert code == 2 and "every other message was printed" in err and "skipped a zstd chunk" in err
    assert 250 < len(lines) < 300 and '"i":299' in lines[-1]
    code, out, _ = run(capsys, "recover", path)
    assert code == 0 and "nothing to recover" not in out and path.exists()
