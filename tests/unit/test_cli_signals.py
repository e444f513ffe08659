"""SIGTERM and SIGHUP (a dropped SSH session) during a robot command: the arm is stopped,
the recording finished (no `.mcap.part`), the signal named, exit 128 + signo. Real subprocesses."""

import signal
import subprocess
import sys
import threading

import pytest

from app.cli import signals
from app.cli.signals import Interrupted, SignalStop, exit_status
from recordings.reader import Recording

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")

CLI = [sys.executable, "-c", "import sys; from app.cli import main; sys.exit(main())"]


def _start(record_dir, *argv):
    return subprocess.Popen(
        [*CLI, "--record-dir", str(record_dir), *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for_line(stream, needle, timeout_s=30.0):
    """The stderr lines up to the first holding `needle` (fails after `timeout_s`)."""
    lines, found = [], threading.Event()

    def read():
        for line in stream:
            lines.append(line)
            if needle in line:
                found.set()
                return

    threading.Thread(target=read, daemon=True).start()
    assert found.wait(timeout_s), f"no {needle!r} on stderr within {timeout_s} s: {lines}"
    return lines


def _finished_recording(record_dir):
    assert not list(record_dir.glob("*.part")), "a half-written recording was left"
    (path,) = record_dir.glob("*.mcap")
    with Recording.open(path) as rec:
        assert rec.summary.message_count > 0 and rec.summary.problem == ""
    return path


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_a_signal_during_hanoi_stops_the_arm_and_finishes_the_recording(tmp_path, signum):
    # The real-time simulator: still moving when the signal comes.
    proc = _start(tmp_path, "hanoi", "--from", "1", "--to", "3", "--blocks", "2")
    try:
        before = _wait_for_line(proc.stderr, "approach")
        proc.send_signal(signum)
        rest = proc.stderr.read()
        code = proc.wait(timeout=30)
    finally:
        proc.kill()
    err = "".join(before) + rest
    assert code == 128 + signum, err
    assert "Traceback" not in err, err
    name = signal.Signals(signum).name
    assert f"rhino-lab: hanoi: {name}: stopped the arm" in err, err
    assert "recorded this session in" in err, err
    _finished_recording(tmp_path)


def test_sigterm_during_move_stops_the_arm(tmp_path):
    # No progress lines for a move: the recording's first flush is the sign it runs;
    # a start-up before the handlers are set would end with -15, which fails here.
    proc = _start(tmp_path, "--protocol", "mark4", "move", "0", "0", "0", "300", "300")
    try:
        deadline = threading.Event()
        for _ in range(300):
            if list(tmp_path.glob("*.part")):
                break
            deadline.wait(0.05)
        deadline.wait(0.5)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 143, err
    assert "rhino-lab: move: SIGTERM: stopped the arm (every motor halted where it was)" in err
    _finished_recording(tmp_path)


def test_one_path_for_the_three_signals():
    calls, before = [], signal.getsignal(signal.SIGTERM)
    with SignalStop(lambda: calls.append("stop")) as watch:
        signal.raise_signal(signal.SIGINT)  # handled: no KeyboardInterrupt
        assert watch.signum == signal.SIGINT and calls == ["stop"]
        with pytest.raises(Interrupted):
            signal.raise_signal(signal.SIGTERM)  # a second one gives up waiting
    assert calls == ["stop"] and exit_status(watch.signum) == 130
    assert signal.getsignal(signal.SIGTERM) is before  # put back


def test_an_app_that_cannot_close_is_ended_with_its_recording_finished(monkeypatch):
    # A gone terminal can leave the UI thread stuck: the exit request never runs.
    class StuckApp:
        def __init__(self):
            self.stopped = threading.Event()
            self.session = self

        def call_from_thread(self, *args, **kwargs):
            threading.Event().wait(5)  # the loop never answers

        def exit(self, return_code):
            raise AssertionError("never reached")

        def stop_recording(self):
            self.stopped.set()
            return "/tmp/rhino-20261217.mcap"

    ended = []
    done = threading.Event()
    monkeypatch.setattr(signals, "_exit", lambda status: (ended.append(status), done.set()))
    app = StuckApp()
    threading.Thread(target=signals.close_app, args=(app, signal.SIGHUP, 0.05), daemon=True).start()
    assert done.wait(3), "the watchdog did not end the process"
    assert app.stopped.is_set() and ended == [129]


def test_the_exit_request_carries_the_signals_status(monkeypatch):
    class App:
        session = None

        def call_from_thread(self, fn, **kwargs):
            fn(**kwargs)

        def exit(self, return_code):
            self.code = return_code

    monkeypatch.setattr(signals, "_last_resort", lambda *a: None)  # the process lives on in a test
    app = App()
    signals.close_app(app, signal.SIGTERM, grace_s=0.01)
    assert app.code == 143
