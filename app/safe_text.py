"""Outside text for the screen: control characters visible (`rhino.text.visible`), markup
not interpreted, cut to a length.

Everything a widget shows that came from the network, a file, a recording or the command
line (a station's state, a program's name, a path, a client's topic) goes through `shown`
(for markup strings: Static, notify, the Log pane's lines) or `shown_text` (a Rich
`Text`, which is never read as markup).

>>> shown("[/]")
'\\\\[/]'
>>> shown("rhino/[red]X")
'rhino/\\\\[red]X'
>>> shown("moving\\x1b[2J")  # "[2J" is no tag: markup leaves it be
'moving␛[2J'
>>> shown_text("[b]x[/b]").plain
'[b]x[/b]'
"""

from __future__ import annotations

from rich.markup import escape
from rich.text import Text

from rhino.text import LINE_MAX_CHARS, NAME_MAX_CHARS, visible


def shown(text: object, max_chars: int = LINE_MAX_CHARS) -> str:
    """`text` as a markup string that shows exactly its (visible, cut) characters."""
    return escape(visible(text, max_chars))


def shown_name(text: object) -> str:
    """A name from outside, for markup: `shown`, cut to a name's length."""
    return shown(text, NAME_MAX_CHARS)


def shown_text(text: object, max_chars: int = LINE_MAX_CHARS, style: str = "") -> Text:
    """`text` as a Rich `Text` (no markup is read), its control characters visible."""
    return Text(visible(text, max_chars), style=style)


__all__ = ["shown", "shown_name", "shown_text"]
