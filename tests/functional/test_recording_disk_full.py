"""A full disk while the app records (issue 25): said at once, the session goes on, quitting ends cleanly."""

import pytest

from tests.full_disk import install
from tests.pilot_waits import tap


@pytest.fixture
def disk_and_app(make_test_app, tmp_path, monkeypatch):
    """A disk that fills when the test says so (tests.full_disk), and an app recording into `tmp_path` on it."""
    disk = install(monkeypatch)
    return disk, make_test_app(record=True, record_dir=tmp_path)


async def first_flush(app, pilot, wait_for):
    """Wait for the first snapshot and the recorder's first flush; the recorder."""
    await wait_for(pilot, lambda: app.robot.latest is not None)
    recorder = app.session.recording.recorder
    await wait_for(pilot, lambda: recorder.flushes >= 1, what="a first flush")
    return recorder


async def test_a_full_disk_is_said_at_once_the_session_goes_on_and_quit_finishes_the_file(
        disk_and_app, wait_for, tmp_path):
    from recordings.reader import Recording

    disk, app = disk_and_app
    async with app.run_test(size=(160, 40)) as pilot:
        await first_flush(app, pilot, wait_for)
        disk.room_bytes, disk.freed_bytes = 0, 100  # the cut back gives room for the seal
        header = app.query_one("#session-header")
        await wait_for(pilot, lambda: "stopped, disk full" in str(header.render()), what="the header says it")
        assert ".mcap" not in str(header.render())
        assert any("recording stopped: disk full" in line for line in app.activity.lines)
        app.main_screen.start_recording()  # not "already recording into ...": it has stopped
        await wait_for(pilot, lambda: any("Stop recording finishes it" in n.message for n in app._notifications),
                       what="the notice")
        await tap(pilot, "a", "a")  # the arm still jogs
        await wait_for(pilot, lambda: app.robot.latest.status.counts["F"] == 20)
        await pilot.press("ctrl+q")
    assert app.return_code == 0
    (path,) = tmp_path.glob("*.mcap")
    assert not list(tmp_path.glob("*.part"))
    assert app.exit_message.startswith("rhino-lab: the recording stopped early: disk full")
    assert str(path) in app.exit_message
    with Recording.open(path) as rec:  # what was written before the disk filled, finished
        assert rec.summary.finished and not rec.summary.problem and rec.summary.message_count >= 1
        assert rec.summary.topics["/rhino/encoders"].count >= 1
        from app.cli.recording_files import replay_refusal

        assert replay_refusal(str(path), rec.summary) == ""  # `rhino-lab replay` takes it


async def test_a_disk_that_stays_full_still_quits_cleanly_and_keeps_a_readable_part(
        disk_and_app, wait_for, tmp_path):
    from recordings.reader import Recording

    disk, app = disk_and_app
    async with app.run_test(size=(160, 40)) as pilot:
        recorder = await first_flush(app, pilot, wait_for)
        disk.room_bytes = 0  # and nothing is freed: not even the seal fits
        await wait_for(pilot, lambda: bool(recorder.error), what="the failed write")
        await pilot.press("ctrl+q")
    assert app.return_code == 0
    (part,) = tmp_path.glob("*.mcap.part")
    assert not list(tmp_path.glob("*.mcap"))
    assert "the recording stopped early: disk full" in app.exit_message
    assert "rhino-lab recover" in app.exit_message
    with Recording.open(part) as rec:  # whole records, only the footer missing
        assert rec.summary.message_count >= 1 and not rec.damage
