"""The e-stop key taken on Textual's input thread, so the halt never waits for the UI loop.

Textual's driver reads the terminal on its own thread, parses the bytes into
events there (`Driver.process_message`) and only then posts them to the app's
loop. A handler that holds that loop (a big file, a redraw) would hold the
e-stop too (issue 25: 13 s late). `tap_estop_key` wraps the driver's
`process_message`: an `ESTOP_KEY` press calls `on_estop()` right there, on
the input thread, and then goes on to the loop as before, where the app shows
the e-stop it already sent (`EstopTap.take_sent`). `on_estop()` says whether
it sent one: a replay or a watched station has no controller here, and the
loop does their whole e-stop, as it does for an `on_estop()` that raised
(kept in `problem`: the input thread must live on, or no key would come).

>>> from textual import events
>>> tap = EstopTap(lambda: print("halt") or True)
>>> tap.saw(events.Key("ctrl+e", None)), tap.saw(events.Key("a", "a"))
halt
(True, False)
>>> tap.take_sent(), tap.take_sent()
(True, False)
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from textual import events
from textual.driver import Driver
from textual.message import Message

from app import keymap


class EstopTap:
    """Counts the e-stops sent on the input thread that the app's loop has not yet shown."""

    def __init__(self, on_estop: Callable[[], bool], key: str = keymap.ESTOP_KEY) -> None:
        self.on_estop = on_estop
        self.key = key
        self.problem: Exception | None = None
        self._lock = threading.Lock()
        self._sent = 0

    def saw(self, message: Message) -> bool:
        """On the input thread: True when `message` is the e-stop key and its halt was sent."""
        if not (isinstance(message, events.Key) and message.key == self.key):
            return False
        try:
            sent = self.on_estop()
        except Exception as exc:  # noqa: BLE001 - the loop's e-stop is the fallback; this thread lives
            self.problem = exc
            return False
        if sent:
            with self._lock:
                self._sent += 1
        return sent

    def take_sent(self) -> bool:
        """On the loop, for the key's action: True once for each e-stop already sent."""
        with self._lock:
            if self._sent == 0:
                return False
            self._sent -= 1
            return True


def tap_estop_key(driver: Driver, tap: EstopTap) -> None:
    """Every event the driver parses passes `tap` first, on the driver's own thread.

    Any driver (the terminal's, the headless one of `run_test`, the web one): they
    all hand each parsed event to `process_message`, which only posts it on.
    """
    post_on = driver.process_message

    def process_message(message: Message) -> None:
        try:
            tap.saw(message)
        finally:  # the key still reaches the app, which shows the e-stop
            post_on(message)

    driver.process_message = process_message  # type: ignore[method-assign]  # on purpose: this driver's calls pass the tap, then its own method
