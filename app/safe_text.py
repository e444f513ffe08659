"""Outside text for the screen: control characters visible (`rhino.text.visible`), markup
not interpreted, cut to a length.

Everything a widget shows that came from the network, a file, a recording or the command
line (a station's state, a program's name, a path, a client's topic) goes through `shown`
(for markup strings: Static, notify, the Log pane's lines) or `shown_text` (a Rich
`Text`, which is never read as markup). A line the app wrote itself and a recording gives
back (a pane's recorded message) carries the app's own markup by design, but the file may
say anything: `recorded_line` keeps its colours and nothing that acts. A `/log` line is
recorded as the characters the Log pane showed (`markup_plain`) and replayed as such
(`shown_text`): what a file named there says is shown again, never read as markup.

>>> shown("[/]")
'\\\\[/]'
>>> shown("rhino/[red]X")
'rhino/\\\\[red]X'
>>> shown("moving\\x1b[2J")  # "[2J" is no tag: markup leaves it be
'moving␛[2J'
>>> shown_text("[b]x[/b]").plain
'[b]x[/b]'
>>> recorded_line("[red]jog F failed[/] [@click=app.quit]quit[/]\x1b]2;X\x07").plain
'jog F failed quit␛]2;X␇'
>>> recorded_line("load failed: [/]").plain  # not markup after all: shown as it is
'load failed: [/]'
"""

from __future__ import annotations

from rich.markup import escape
from rich.style import Style
from rich.text import Span, Text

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


def markup_plain(markup: str) -> str:
    """The characters a markup string shows (what a recorded `/log` line keeps of a Log pane
    line: its words, not its colours); a string that is no valid markup is its own text.

    >>> markup_plain("[red]load failed: " + shown("[/]x.toml") + "[/]")
    'load failed: [/]x.toml'
    >>> markup_plain("[/] stray")
    '[/] stray'
    """
    try:
        return Text.from_markup(markup).plain
    except Exception:  # MarkupError: a line that was never markup (the pane shows it escaped)
        return markup


def recorded_line(text: object, max_chars: int = LINE_MAX_CHARS) -> Text:
    """A line from a recording that may carry the app's markup (a replayed `/log` line, a
    pane's recorded message), as a Rich `Text`: control characters visible, cut to
    `max_chars`, its styles kept, but no action (`[@click=...]`) and no link, since the
    file, not the app, may have written them; a line whose markup does not parse is shown
    as its characters.

    >>> line = recorded_line("[b red]E-STOP[/]: [link=file:///x]every[/link] motor [nonsense]halted")
    >>> line.plain, [str(span.style) for span in line.spans]
    ('E-STOP: every motor halted', ['bold red'])
    """
    raw = visible(text, max_chars)
    try:
        parsed = Text.from_markup(raw)
    except Exception:  # MarkupError, or a bad @-tag's arguments: whatever the file says, no crash
        return Text(raw)
    spans = []
    for span in parsed.spans:
        style = _inert_style(span.style)
        if style is not None and style != Style.null():
            spans.append(Span(span.start, span.end, style))
    return Text(parsed.plain, spans=spans)


def _inert_style(style: str | Style) -> Style | None:
    """`style` without its actions and links; None for a style that does not parse."""
    try:
        parsed = style if isinstance(style, Style) else Style.parse(style)
    except Exception:  # StyleSyntaxError: a tag that is no style ("[nonsense]")
        return None
    return parsed.clear_meta_and_links()


__all__ = ["markup_plain", "recorded_line", "shown", "shown_name", "shown_text"]
