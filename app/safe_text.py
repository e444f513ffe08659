"""Outside text for the screen: control characters visible (`rhino.text.visible`), markup
not interpreted, cut to a length.

Everything a widget shows that came from the network, a file, a recording or the command
line (a station's state, a program's name, a path, a client's topic) goes through `shown`
(for markup strings: Static, Label, notify, the Log pane's lines) or `shown_text` (a Rich
`Text`, which is never read as markup: a DataTable cell).

The app's markup is Textual's: the Log pane reads its lines with it too (`log_text`). Rich's
`escape` is no escape for it: it leaves `[/` and `[1` as they are, and Textual opens a tag at
every `[` that no backslash precedes (a program named `[/` ended the app). `shown` escapes
every `[`, so that neither Textual nor Rich (a DataTable's string cells) opens a tag in it;
in a Rich-markup place `shown_text` is still the better choice (a backslash before `[` may
show doubled there). A line the app wrote itself and a recording gives back (a pane's recorded message)
carries the app's markup by design, but the file may say anything: `recorded_line` keeps
its colours and nothing that acts. A `/log` line is recorded as the characters the Log pane
showed (`markup_plain`) and replayed as such (`shown_text`).

>>> shown("[/]")
'\\\\[/]'
>>> shown("rhino/[red]X [/")
'rhino/\\\\[red]X \\\\[/'
>>> shown("moving\\x1b[2J")
'moving␛\\\\[2J'
>>> shown_text("[b]x[/b]").plain
'[b]x[/b]'
>>> recorded_line("[red]jog F failed[/] [@click=app.quit]quit[/]\\x1b]2;X\\x07").plain
'jog F failed quit␛]2;X␇'
>>> recorded_line("load failed: [/]").plain  # not markup after all: shown as it is
'load failed: [/]'
"""

from __future__ import annotations

import dataclasses
import re

from rich.text import Text
from textual.content import Content, Span
from textual.style import Style

from rhino.text import LINE_MAX_CHARS, NAME_MAX_CHARS, visible

# After a backslash that ends an escaped text, the markup that follows (`[/]`) would be read
# as escaped: a zero-width space between them keeps it markup and shows nothing.
_BACKSLASH_GUARD = "\u200b"
_BACKSLASH = "\\"
_BRACKET = re.compile(r"(\\*)\[")


def _escaped_bracket(match: re.Match[str]) -> str:
    # Textual reads `\[` as `[` and keeps the backslashes before it; Rich halves a run of
    # backslashes before a tag and opens the tag when the run is even. An odd run is an
    # escape to both: exact in Textual for the usual none (or an even number) before `[`.
    before = len(match.group(1))
    return "\\" * (before + 1 if before % 2 == 0 else before + 2) + "["


def _escaped(text: str) -> str:
    r"""`text` as markup that shows its characters and opens no tag, in Textual's markup
    (exactly, but for one more backslash before a `[` that an odd number of them precede)
    and in Rich's (a DataTable's string cells; a backslash may show doubled there).

    >>> Content.from_markup(_escaped("a[b] [/ [@click=app.quit]")).plain
    'a[b] [/ [@click=app.quit]'
    >>> len(Content.from_markup(_escaped(_BACKSLASH + "[b]")).plain)  # one backslash more: 5, not 4
    5
    """
    out = _BRACKET.sub(_escaped_bracket, text)
    return out + _BACKSLASH_GUARD if out.endswith("\\") else out


def shown(text: object, max_chars: int = LINE_MAX_CHARS) -> str:
    """`text` as a markup string that shows exactly its (visible, cut) characters."""
    return _escaped(visible(text, max_chars))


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
        return Content.from_markup(markup).plain.replace(_BACKSLASH_GUARD, "")
    except Exception:  # MarkupError: a line that was never markup
        return markup


def log_text(markup: str) -> Text:
    """A Log pane line (the app's markup, outside text in it `shown`) as a Rich `Text` for
    the pane (a RichLog, which would read Rich's markup, another dialect): read as Textual
    markup like every other widget's text; a line that is no markup shown as its characters.

    >>> line = log_text("[dim]12:00:00[/] [red]load failed: " + shown("[/]x") + "[/]")
    >>> line.plain, [(s.start, s.end, str(s.style)) for s in line.spans]
    ('12:00:00 load failed: [/]x', [(0, 8, 'dim'), (9, 26, '#ff0000')])
    """
    try:
        content = Content.from_markup(markup)
    except Exception:  # MarkupError: shown as it is, never a crash
        return shown_text(markup)
    text = Text(content.plain.replace(_BACKSLASH_GUARD, ""))
    for span in _inert_spans(content):
        text.stylize(span.style.rich_style, span.start, span.end)
    return text


def recorded_line(text: object, max_chars: int = LINE_MAX_CHARS) -> Content:
    """A text from a recording that may carry the app's markup (a pane's recorded message),
    as `Content`: control characters visible, cut to `max_chars`, its styles kept, but no
    action (`[@click=...]`) and no link, since the file, not the app, may have written them;
    a text whose markup does not parse is shown as its characters.

    >>> line = recorded_line("[b red]E-STOP[/]: [link='file:///x']every[/link] motor [nonsense]halted")
    >>> line.plain, [(s.start, s.end, s.style.bold) for s in line.spans]
    ('E-STOP: every motor halted', [(0, 6, True)])
    """
    raw = visible(text, max_chars)
    try:
        content = Content.from_markup(raw)
    except Exception:  # MarkupError: whatever the file says, no crash
        return Content(raw)
    return Content(content.plain, _inert_spans(content))


def _inert_spans(content: Content) -> list[Span]:
    """`content`'s spans with their styles parsed, less actions and links; a style that does
    not parse (`[nonsense]`, a colour that is none) is dropped, as it would fail to draw."""
    spans = []
    for span in content.spans:
        try:
            style = span.style if isinstance(span.style, Style) else Style.parse(span.style)
        except Exception:  # ColorParseError and the like
            continue
        style = dataclasses.replace(style, link=None, _meta=None)
        if style:
            spans.append(Span(span.start, span.end, style))
    return spans


__all__ = ["log_text", "markup_plain", "recorded_line", "shown", "shown_name", "shown_text"]
