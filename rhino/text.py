"""Text from outside (the network, a file, a recording, a command line) made safe to show.

A terminal obeys the bytes it is given: an ESC from a lab-room member's status can
wipe the classroom's screen, a BEL sequence can set the window's title. `visible()`
makes every control and format character visible (its Unicode control picture, or
an escape such as ``\\u202e``) and cuts the text to a length, so what a client,
a file or a recording says is shown, never obeyed. The app escapes markup on top
(`app.safe_text.shown`); the command line prints `visible()` as it is.

`LineBudget` rate-limits the log lines one source (a Foxglove client, a lab-room
sender) may write, and counts what it dropped, so a flood costs one line a second.

>>> visible("moving\\x1b[2J")
'moving␛[2J'
>>> visible("title\\x1b]2;PWNED\\x07 ok")
'title␛]2;PWNED␇ ok'
>>> visible("a\\nb\\tc")
'a␊b␉c'
>>> visible("x" * 30, max_chars=10)
'xxxxxxxxx…'
>>> visible(12.5), visible(None)
('12.5', 'None')
>>> visible("abc\\u202edef\\x9b")
'abc\\\\u202edef\\\\x9b'
"""

from __future__ import annotations

import time
import unicodedata
from collections.abc import Callable
from dataclasses import dataclass, field

# The longest a single outside text is shown (a name, a state, a message); a log line
# from outside gets more, since it carries a sentence.
NAME_MAX_CHARS = 80
LINE_MAX_CHARS = 400

_ELLIPSIS = "…"


def _shown_char(ch: str) -> str:
    code = ord(ch)
    if code < 0x20:
        return chr(0x2400 + code)  # ␀ .. ␟, the control pictures
    if code == 0x7F:
        return "␡"
    category = unicodedata.category(ch)
    if category in ("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"):
        # C1 controls (0x9b is a CSI on some terminals), bidi overrides, unassigned.
        return f"\\x{code:02x}" if code <= 0xFF else f"\\u{code:04x}" if code <= 0xFFFF else f"\\U{code:08x}"
    return ch


def visible(text: object, max_chars: int = LINE_MAX_CHARS) -> str:
    """`text` (anything: it is made a string) with every control character visible, at most
    `max_chars` characters long (cut with "…")."""
    raw = text if isinstance(text, str) else str(text)
    if len(raw) > max_chars * 4:  # no need to look at more than can be shown
        raw = raw[: max_chars * 4]
    shown = "".join(_shown_char(ch) if not ch.isprintable() or ord(ch) == 0x7F else ch for ch in raw)
    if len(shown) > max_chars:
        return shown[: max(max_chars - 1, 0)] + _ELLIPSIS
    return shown


def visible_name(text: object) -> str:
    """A name from outside (a station, a topic, a sender, a file): `visible`, cut shorter."""
    return visible(text, NAME_MAX_CHARS)


@dataclass
class LineBudget:
    """At most `lines_per_s` log lines a second from each source, counting the rest.

    `admit(source)` says whether this line may be written; `dropped(source)` is how many
    were refused since the last admitted one, for a line such as "(41 more dropped)".

    >>> now = [0.0]
    >>> budget = LineBudget(lines_per_s=2, clock=lambda: now[0])
    >>> [budget.admit("client 1") for _ in range(5)]
    [True, True, False, False, False]
    >>> now[0] = 1.0
    >>> budget.admit("client 1"), budget.take_dropped("client 1"), budget.take_dropped("client 1")
    (True, 3, 0)
    """

    lines_per_s: float = 5.0
    clock: Callable[[], float] = time.monotonic
    _window_start: dict[str, float] = field(default_factory=dict)
    _used: dict[str, int] = field(default_factory=dict)
    _dropped: dict[str, int] = field(default_factory=dict)

    def admit(self, source: str) -> bool:
        now = self.clock()
        start = self._window_start.get(source)
        if start is None or now - start >= 1.0:
            self._window_start[source], self._used[source] = now, 0
        if self._used[source] < self.lines_per_s:
            self._used[source] += 1
            return True
        self._dropped[source] = self._dropped.get(source, 0) + 1
        return False

    def take_dropped(self, source: str) -> int:
        """How many lines from `source` were dropped since this was last asked (then 0)."""
        return self._dropped.pop(source, 0)

    def forget(self, source: str) -> int:
        """`source` is gone (a client left); returns what it had dropped and not yet told."""
        self._window_start.pop(source, None)
        self._used.pop(source, None)
        return self._dropped.pop(source, 0)


__all__ = ["LINE_MAX_CHARS", "NAME_MAX_CHARS", "LineBudget", "visible", "visible_name"]
