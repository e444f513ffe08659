"""The recorder on real files: .part while writing, flush cadence, metadata, kill -9, recovery at start."""

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from mcap.reader import make_reader

from recordings.errors import RecordingError
from recordings.reader import Recording
from recordings.recorder import Recorder
from recordings.recovery import stale_parts
from recordings.session import SessionInfo, new_recording_path, start_session_recording
from rhino.topics.bus import JOINT_STATES, LOG, Bus
from rhino.topics.messages import JointStates, LogLine


def wait_for(predicate, timeout_s=5.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return False


def test_part_file_while_recording_then_renamed(tmp_path):
    bus = Bus()
    rec = Recorder(tmp_path / "a.mcap")
    rec.start(bus)
    assert (tmp_path / "a.mcap.part").exists() and not (tmp_path / "a.mcap").exists()
    bus.publish(LOG, LogLine("x"))
    assert rec.stop() == tmp_path / "a.mcap"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mcap"]
    assert rec.written == 1


def test_refuses_to_overwrite_an_existing_recording(tmp_path):
    (tmp_path / "a.mcap").write_bytes(b"precious")
    with pytest.raises(RecordingError, match="exists already"):
        Recorder(tmp_path / "a.mcap").start(Bus())
    assert (tmp_path / "a.mcap").read_bytes() == b"precious"


def test_flushes_about_every_interval_so_the_part_file_is_readable(tmp_path):
    bus = Bus()
    rec = Recorder(tmp_path / "a.mcap", flush_interval_s=0.1)
    rec.start(bus)
    for i in range(5):
        bus.publish(LOG, LogLine(str(i)))
    assert wait_for(lambda: rec.flushes >= 1)
    with Recording.open(rec.part_path) as part:  # the unfinished file, read by a scan
        assert not part.summary.finished
        assert [json.loads(m.data)["message"] for m in part.iter_messages()] == ["0", "1", "2", "3", "4"]
    rec.stop()


def test_no_flush_while_idle(tmp_path):
    rec = Recorder(tmp_path / "a.mcap", flush_interval_s=0.02)
    rec.start(Bus())
    time.sleep(0.15)
    assert rec.flushes == 0
    rec.stop()


def test_session_metadata_and_config_attachment(tmp_path, config):
    bus = Bus()
    session = start_session_recording(tmp_path, bus, config, SessionInfo("mark3", "/dev/ttyUSB0", "pendant"))
    bus.publish(JOINT_STATES, JointStates.from_angles_deg([0, 90, -90, 0, 0]))
    path = session.stop()
    assert session.stop() == path and not session.active
    with open(path, "rb") as f:
        reader = make_reader(f)
        (meta,) = list(reader.iter_metadata())
        att, urdf = list(reader.iter_attachments())
    assert meta.name == "session"
    assert meta.metadata["robot"] == "Rhino XR-4"
    assert meta.metadata["protocol"] == "mark3" and meta.metadata["port"] == "/dev/ttyUSB0"
    assert meta.metadata["app_version"] and meta.metadata["app"] == "rhino-lab"
    assert att.name == "robot.toml" and att.media_type == "application/toml"
    assert b'name = "Rhino XR-4"' in att.data
    assert urdf.name == "robot.urdf" and b'<robot name="Rhino XR-4">' in urdf.data


def test_no_record_dir_records_nothing(tmp_path, config):
    session = start_session_recording(None, Bus(), config, SessionInfo())
    assert not session.active and session.path is None and session.stop() is None


def test_new_names_do_not_collide(tmp_path):
    first = new_recording_path(tmp_path, now=0)
    first.with_name(first.name + ".part").write_bytes(b"")
    second = new_recording_path(tmp_path, now=0)
    assert first != second and second.name.endswith("-2.mcap")


def crash_snapshot(tmp_path, name, messages):
    """What a crash leaves: the .part bytes after a flush, while the recorder still runs."""
    bus = Bus()
    live = Recorder(tmp_path / "live" / "x.mcap", flush_interval_s=0.05)
    live.start(bus)
    for i in range(messages):
        bus.publish(LOG, LogLine(str(i)))
    assert wait_for(lambda: live.flushes >= 1)
    target = tmp_path / name
    shutil.copyfile(live.part_path, target)
    live.stop()
    return target


def test_stale_part_is_recovered_at_start_and_the_live_one_is_left_alone(tmp_path, config):
    stale = crash_snapshot(tmp_path, "rhino-old.mcap.part", 7)
    bus = Bus()
    session = start_session_recording(tmp_path, bus, config, SessionInfo("sim"))
    assert [r.output.name for r in session.recovered] == ["rhino-old.mcap"]
    assert not stale.exists()
    with Recording.open(tmp_path / "rhino-old.mcap") as rec:
        assert rec.summary.topics[LOG].count == 7 and rec.summary.finished
    # A second session while the first is recording must not touch the first's .part.
    assert stale_parts(tmp_path) == []
    other = start_session_recording(tmp_path, Bus(), config, SessionInfo("sim"))
    assert other.recovered == () and session.recorder.part_path.exists()
    other.stop()
    session.stop()


def test_unreadable_stale_part_is_moved_aside(tmp_path, config):
    (tmp_path / "junk.mcap.part").write_bytes(b"")
    session = start_session_recording(tmp_path, Bus(), config, SessionInfo())
    assert "empty file" in session.problems[0]
    assert (tmp_path / "junk.mcap.part.unreadable").exists()
    session.stop()


CHILD = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from rhino.topics.bus import Bus, LOG
    from rhino.config import load_default_config
    from rhino.topics.messages import LogLine
    from recordings.session import SessionInfo, start_session_recording

    bus = Bus()
    session = start_session_recording(Path(sys.argv[1]), bus, load_default_config(), SessionInfo("sim"))
    print("part", session.recorder.part_path, flush=True)
    i = 0
    while True:
        bus.publish(LOG, LogLine(str(i)))
        print(i, time.monotonic(), flush=True)
        i += 1
        time.sleep(0.01)
    """
)


def test_kill_9_loses_at_most_about_one_second(tmp_path):
    from recordings.recovery import recover_file

    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(tmp_path)], stdout=subprocess.PIPE, text=True
    )
    try:
        first = proc.stdout.readline().split()
        assert first[0] == "part", first
        part = tmp_path / os.path.basename(first[1])
        published = {}
        start = None
        # Anywhere between two flushes, so the bound is tested, not one lucky phase.
        kill_after_s = 2.0 + random.random()
        for line in proc.stdout:
            i, t = line.split()
            published[int(i)] = float(t)
            start = start or float(t)
            if float(t) - start > kill_after_s:
                break
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
    assert part.exists() and not part.with_suffix("").exists()
    result = recover_file(part)
    with Recording.open(result.output) as rec:
        got = [int(json.loads(m.data)["message"]) for m in rec.iter_messages()]
    assert got == list(range(len(got))), "the recovered messages are a prefix of what was published"
    last_seen = max(published)
    kept = got[-1]
    lost_s = published[last_seen] - published[min(kept, last_seen)]
    print(f"kill -9: kept {kept} of {last_seen}, lost {lost_s:.2f} s")
    assert lost_s <= 1.5, f"lost {lost_s:.2f} s of messages (kept up to {kept}, published {last_seen})"


def test_a_message_that_cannot_be_encoded_is_counted_not_fatal(tmp_path):
    from rhino.topics.bus import Envelope

    rec = Recorder(tmp_path / "a.mcap")
    rec.start(None)
    rec.put(Envelope("/not/in/the/catalog", LogLine("x"), 1))
    rec.put(Envelope(LOG, "not a LogLine", 2))
    rec.put(Envelope(LOG, LogLine("fine"), 3))
    path = rec.stop()
    assert rec.failed_encodes == 2 and rec.written == 1
    with Recording.open(path) as r:
        assert r.summary.message_count == 1


def test_full_queue_drops_and_counts(tmp_path):
    from rhino.topics.bus import Envelope

    rec = Recorder(tmp_path / "a.mcap", queue_limit=3)
    # Not started: nothing drains the queue, so the fourth put is dropped.
    for i in range(4):
        rec.put(Envelope(LOG, LogLine(str(i)), i))
    assert rec.dropped == 1


def test_queued_camera_pixels_are_bounded(tmp_path):
    import numpy as np

    from rhino.topics.bus import CAMERA_IMAGE, Envelope
    from rhino.topics.vision_messages import CameraFrame

    frame = CameraFrame(np.zeros((100, 100, 3), np.uint8))  # 30 000 bytes
    rec = Recorder(tmp_path / "a.mcap", queue_bytes_limit=100_000)
    for i in range(5):  # not started: nothing drains
        rec.put(Envelope(CAMERA_IMAGE, frame, i))
    rec.put(Envelope(LOG, LogLine("small messages still fit"), 9))
    assert rec.dropped == 2 and rec._queue.qsize() == 4


def test_recover_refuses_a_part_that_a_live_session_writes(tmp_path):
    from recordings.recovery import recover_file

    rec = Recorder(tmp_path / "live.mcap")
    rec.start(Bus())
    with pytest.raises(RecordingError, match="still writing it"):
        recover_file(rec.part_path)
    assert rec.stop() == tmp_path / "live.mcap"


def test_a_name_taken_between_choosing_and_creating_it_takes_the_next(tmp_path, config, monkeypatch):
    """Two stations of a lab room started in the same second into one folder: the second to
    create the file takes the next free name instead of ending with "File exists"."""
    import recordings.session as session_module

    real = session_module.new_recording_path
    taken = real(tmp_path)
    taken.with_name(taken.name + ".part").write_bytes(b"another process's recording")
    chosen = iter([taken])  # the first choice was made before the other process created its file
    monkeypatch.setattr(session_module, "new_recording_path", lambda folder: next(chosen, None) or real(folder))
    bus = Bus()
    session = start_session_recording(tmp_path, bus, config, SessionInfo("mark3", "sim", "station"), recover=False)
    path = session.stop()
    assert path != taken and path.exists()
    assert taken.with_name(taken.name + ".part").read_bytes() == b"another process's recording"  # untouched


# ------------------------------------------------------------------ a full disk (issue 25)
def _logs(rec, texts, t0=0):
    from rhino.topics.bus import Envelope

    for i, text in enumerate(texts):
        rec.put(Envelope(LOG, LogLine(text), t0 + i + 1))


def _recording_cut_by_a_full_disk(tmp_path, monkeypatch, freed_bytes):
    """5 messages flushed, then the disk fills while 5 more are written; the cut back to
    whole records gives `freed_bytes` back."""
    from tests.full_disk import install

    disk = install(monkeypatch)
    errors = []
    rec = Recorder(tmp_path / "a.mcap", flush_interval_s=0.02, on_error=errors.append)
    rec.start(None)
    _logs(rec, [f"before {i}" for i in range(5)])
    assert wait_for(lambda: rec.flushes >= 1 and rec._queue.empty())
    disk.room_bytes, disk.freed_bytes = 100, freed_bytes  # the next chunk is cut in the middle
    _logs(rec, [f"after {i}" for i in range(5)], t0=100)
    assert wait_for(lambda: bool(errors))
    _logs(rec, ["later"], t0=200)  # dropped: the recording has stopped
    return rec, errors


def test_a_full_disk_stops_the_recording_says_so_once_and_finishes_what_was_written(tmp_path, monkeypatch):
    rec, errors = _recording_cut_by_a_full_disk(tmp_path, monkeypatch, freed_bytes=100)
    assert errors == ["disk full (No space left on device)"]
    assert rec.error == errors[0]
    path = rec.stop()  # sealed in place: 50 bytes, in the 100 the cut chunk had taken
    assert path == tmp_path / "a.mcap" and not rec.part_path.exists()
    assert rec.lost >= 6 and rec.written == 5
    with Recording.open(path) as r:  # finished (not indexed): replay and export take it
        assert r.summary.finished and not r.summary.problem and not r.summary.indexed
        assert [json.loads(m.data)["message"] for m in r.iter_messages()] == [f"before {i}" for i in range(5)]
        assert not r.damage


def test_a_full_disk_that_stays_full_keeps_a_readable_part_and_says_how_to_finish_it(tmp_path, monkeypatch):
    rec, errors = _recording_cut_by_a_full_disk(tmp_path, monkeypatch, freed_bytes=0)
    with pytest.raises(RecordingError, match=r"stopped early: disk full .*5 messages written before.*rhino-lab recover"):
        rec.stop()
    assert not (tmp_path / "a.mcap").exists()
    with Recording.open(rec.part_path) as r:  # cut back to whole records: nothing but the footer is missing
        assert [json.loads(m.data)["message"] for m in r.iter_messages()] == [f"before {i}" for i in range(5)]
        assert not r.damage


def test_a_disk_full_before_the_first_message_leaves_no_part(tmp_path, monkeypatch):
    from tests.full_disk import install

    install(monkeypatch).room_bytes = 10
    with pytest.raises(RecordingError, match="cannot start the recording: disk full"):
        Recorder(tmp_path / "a.mcap").start(None)
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ names finished meanwhile (issue 25)
def test_a_name_another_session_finishes_between_the_check_and_the_create_is_left_to_it(tmp_path, monkeypatch):
    """Found by eight `status` at once: the other session's .part renamed to NAME.mcap just before
    ours was created under the same name; ours then replaced its file at stop."""
    from recordings.errors import RecordingNameTaken

    final = tmp_path / "a.mcap"
    real_open = os.open

    def create_then_the_other_finishes(path, flags, *args, **kwargs):
        fd = real_open(path, flags, *args, **kwargs)
        if str(path).endswith("a.mcap.part") and not final.exists():
            final.write_bytes(b"the other session's recording")
        return fd

    monkeypatch.setattr(os, "open", create_then_the_other_finishes)
    with pytest.raises(RecordingNameTaken, match="finished meanwhile"):
        Recorder(final).start(None)
    assert final.read_bytes() == b"the other session's recording"
    assert not (tmp_path / "a.mcap.part").exists()


def test_stop_never_replaces_a_file_that_appeared_under_its_name(tmp_path):
    rec = Recorder(tmp_path / "a.mcap")
    rec.start(None)
    (tmp_path / "a.mcap").write_bytes(b"precious")
    with pytest.raises(RecordingError, match="exists already .*rhino-lab recover"):
        rec.stop()
    assert (tmp_path / "a.mcap").read_bytes() == b"precious"
    with Recording.open(tmp_path / "a.mcap.part") as r:  # this session kept, finished even
        assert r.summary.finished


def test_a_session_label_says_when_a_full_disk_stopped_it(tmp_path, config, monkeypatch):
    """What a station's classroom tile shows (not the file's name once nothing goes into it)."""
    from rhino.topics.bus import Envelope
    from tests.full_disk import install

    disk = install(monkeypatch)
    errors = []
    session = start_session_recording(tmp_path, Bus(), config, SessionInfo("sim"), on_error=errors.append)
    assert session.label == session.path.name
    disk.room_bytes = 0
    session.recorder.put(Envelope(LOG, LogLine("x"), 1))
    assert wait_for(lambda: bool(errors), timeout_s=60)  # the next flush finds the disk full
    assert session.label == "stopped, disk full"
    disk.room_bytes = None
    session.stop()
    assert session.label == ""
