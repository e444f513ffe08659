"""SIGINT, SIGTERM and SIGHUP while a robot command runs: one path for all three.

The first signal asks the arm to stop (the driver halts every motor at its
next command slot); the command then finishes its recording, says which
signal stopped it, and exits with the conventional 128 + signal number (130
for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP: a dropped SSH session). A second
signal while stopping gives up waiting (`Interrupted`); the recording is still
finished on the way out.

>>> exit_status(signal.SIGTERM), signal_name(signal.SIGHUP)
(143, 'SIGHUP')
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Callable

# SIGHUP does not exist on Windows.
STOP_SIGNALS = tuple(
    s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP")) if s is not None
)


def exit_status(signum: int) -> int:
    return 128 + int(signum)


def signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


class Interrupted(Exception):
    """A second stop signal: stop waiting for the arm."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(f"{signal_name(signum)} again: stopped waiting for the arm to halt")


class SignalStop:
    """While inside `with`, a stop signal calls `stop()` once; `signum` says which came.

    Handlers are explicit (a background job may have inherited SIGINT ignored)
    and only set in the main thread; the old ones are put back on exit.
    """

    def __init__(self, stop: Callable[[], None]) -> None:
        self.stop = stop
        self.signum: int | None = None
        self._previous: dict[int, object] = {}

    @property
    def name(self) -> str:
        return signal_name(self.signum) if self.signum is not None else ""

    def _handle(self, signum: int, frame) -> None:
        if self.signum is not None:
            raise Interrupted(signum)
        self.signum = signum
        self.stop()

    def __enter__(self) -> SignalStop:
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()


def say(message: str) -> None:
    """A line on stderr; after a SIGHUP the terminal may be gone, and that is no error."""
    try:
        from app.cli.context import printable

        print(f"rhino-lab: {printable(message)}", file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


# After a stop signal the app has this long to close itself. A terminal that is gone
# (a dropped SSH session, a closed tmux) can leave Textual's shutdown waiting for
# ever on output nobody reads; then the recording is finished here and the process ends.
EXIT_GRACE_S = 10.0


def close_app(app, signum: int, grace_s: float = EXIT_GRACE_S) -> None:
    """Stop the arm and ask the app to exit; if it has not gone within `grace_s`,
    finish its recording and end the process (exit status 128 + signum)."""
    watchdog = threading.Thread(target=_last_resort, args=(app, signum, grace_s), name="signal-watchdog", daemon=True)
    watchdog.start()
    service = getattr(app, "service", None)
    try:
        if service is not None:
            service.stop_motion()
        app.call_from_thread(app.exit, return_code=exit_status(signum))
    except Exception:  # noqa: BLE001 - the app may be gone already; nothing is left to stop
        pass


def _last_resort(app, signum: int, grace_s: float) -> None:
    time.sleep(grace_s)
    path = None
    try:
        path = app.session.stop_recording()
    except Exception:  # noqa: BLE001 - whatever state it is in, the process must end
        pass
    finished = f"; recording finished: {path}" if path else ""
    say(f"{signal_name(signum)}: the app did not close within {grace_s:g} s (is its terminal gone?){finished}")
    _exit(exit_status(signum))


def _exit(status: int) -> None:
    os._exit(status)  # the UI thread is stuck: no normal exit can run


def exit_app_on_signals(app) -> None:
    """SIGTERM and SIGHUP close the Textual app as quitting does (the arm stopped, the
    recording finished), with exit status 128 + signo; Ctrl-C stays the app's key."""

    def handle(signum: int, frame) -> None:
        # Off the signal's frame (it may hold a lock of the loop thread), and
        # `call_from_thread` must come from another thread than the app's.
        threading.Thread(target=close_app, args=(app, signum), name="signal-exit", daemon=True).start()

    if threading.current_thread() is not threading.main_thread():
        return
    for signum in STOP_SIGNALS:
        if signum != signal.SIGINT:
            signal.signal(signum, handle)
