"""Bad lab-room options (issue 17): exit 2 with a message saying what is expected, before
anything is recorded or moved."""

from __future__ import annotations

import pytest

from app.cli import main
from tests.lab_room import free_port


@pytest.fixture
def files(tmp_path):
    (tmp_path / "bad.json5").write_text("{ transport: { nonsense: 1 } }")
    from recordings.session import SessionInfo, start_session_recording
    from rhino.config import load_default_config
    from rhino.topics.bus import LOG, Bus
    from rhino.topics.messages import LogLine

    bus = Bus()
    recording = start_session_recording(tmp_path / "rec", bus, load_default_config(), SessionInfo("sim"),
                                        recover=False)
    bus.publish(LOG, LogLine("a line"))
    tmp_path.joinpath("session.path").write_text(str(recording.stop()))
    return tmp_path


CASES = [
    (["--station", "b1", "jog", "B", "10"], "give the lab's router with --zenoh ENDPOINT"),
    (["--station", "a b", "--zenoh", "tcp/127.0.0.1:7447", "jog", "B", "10"], "expected 1-32 letters"),
    (["--station", "b1", "--zenoh", "localhost:7447", "jog", "B", "10"], "expected PROTOCOL/HOST:PORT"),
    (["--station", "b1", "--zenoh-config", "{d}/missing.json5", "jog", "B", "10"], "no such file"),
    (["--station", "b1", "--zenoh-config", "{d}/bad.json5", "jog", "B", "10"], "not a Zenoh config file"),
    (["--station", "b1", "--zenoh-config", "{d}/bad.json5", "hanoi", "--from", "1", "--to", "3"],
     "not a Zenoh config file"),
    (["--zenoh", "tcp/127.0.0.1:7447", "jog", "B", "10"], "need --station NAME"),
    (["classroom"], "give the lab's router"),
    (["classroom", "--zenoh", "tcp/127.0.0.1:{port}"], "cannot join the lab's network"),
    (["router", "--listen", "7447"], "expected PROTOCOL/HOST:PORT"),
    (["router", "--zenoh-config", "{d}/bad.json5", "--listen", "tcp/127.0.0.1:{port}"], "not a Zenoh config file"),
    (["--station-camera-hz", "0", "station"], "expected thumbnails a second"),
    (["station", "--demo", "hanoi", "--port", "/dev/ttyUSB0"], "simulator only"),
]


@pytest.mark.parametrize(("argv", "expected"), CASES, ids=[" ".join(a)[:60] for a, _ in CASES])
def test_bad_lab_room_options_are_refused_with_the_expected_form(argv, expected, files, capsys):
    record_dir = files / "recordings"
    port = free_port()
    argv = [a.format(d=files, port=port) for a in argv]
    assert main(["--record-dir", str(record_dir), *argv]) == 2
    err = capsys.readouterr().err
    assert expected in err, err
    assert err.startswith("rhino-lab") and "Traceback" not in err
    assert not record_dir.exists() or not any(record_dir.iterdir()), "nothing is recorded"


def test_a_replay_is_not_a_station(files, capsys):
    recording = files.joinpath("session.path").read_text()
    assert main(["--station", "b1", "--zenoh", "tcp/127.0.0.1:7447", "replay", recording]) == 2
    assert "a replay is not a station" in capsys.readouterr().err


def test_a_signal_mid_move_ends_a_station_with_its_recording_whole(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    from recordings.reader import Recording
    from rhino.topics.bus import PROGRAM

    record_dir = tmp_path / "recordings"
    process = subprocess.Popen([sys.executable, "-m", "app.cli", "--record-dir", str(record_dir), "station",
                                "--demo", "hanoi", "--camera", "off"], stderr=subprocess.PIPE, text=True)
    time.sleep(4)  # the first move under way
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=30)
    assert process.returncode == 128 + signal.SIGTERM, err
    (path,) = record_dir.glob("*.mcap")
    assert not list(record_dir.glob("*.part")) and "recorded this session" in err
    with Recording.open(path) as recording:
        assert any(True for _ in recording.iter_messages([PROGRAM]))  # the run was on its way
