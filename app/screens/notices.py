"""Words said once: a notice not repeated within a few seconds, a jog's limit note logged once a hold.

A held key refused while the e-stop is on, or a jog held against a joint limit,
would otherwise stack a pile of the same notice (and of the same Log line).
A plain object the main screen keeps; the time comes from `clock_s`.

>>> t = [0.0]; said = SaidOnce(clock_s=lambda: t[0])
>>> said.notice_due("e-stop is on", "jog"), said.notice_due("e-stop is on", "jog")
(True, False)
>>> t[0] = 3.5; said.notice_due("e-stop is on", "jog")
True
>>> said.new_jog_note("F: at its limit"), said.new_jog_note("F: at its limit"), said.new_jog_note("")
(True, False, False)
"""

from __future__ import annotations

import time
from collections.abc import Callable

NOTICE_REPEAT_S = 3.0  # the same notice within this long is not put up again


class SaidOnce:
    """See the module docstring."""

    def __init__(self, repeat_s: float = NOTICE_REPEAT_S, clock_s: Callable[[], float] = time.monotonic) -> None:
        self.repeat_s = repeat_s
        self.clock_s = clock_s
        self._last_notice: tuple[str, str] | None = None
        self._last_notice_s = 0.0
        self._last_jog_note = ""

    def notice_due(self, text: str, title: str) -> bool:
        """Whether this notice goes up (not the same one in the last `repeat_s`)."""
        now = self.clock_s()
        if self._last_notice == (text, title) and now - self._last_notice_s < self.repeat_s:
            return False
        self._last_notice, self._last_notice_s = (text, title), now
        return True

    def new_jog_note(self, note: str) -> bool:
        """Whether a jog's limit note is new (a held key repeats it many times a second); "" resets."""
        new = bool(note) and note != self._last_jog_note
        self._last_jog_note = note
        return new
