"""app.safe_text: outside text for the screen, and a recorded line's safe rule (issue 25)."""

from __future__ import annotations

import itertools
import re

import pytest
from rich.text import Text as RichText
from textual.content import Content

from app.cli.context import printable
from app.safe_text import log_text, markup_plain, recorded_line, shown, shown_name
from rhino.text import LINE_MAX_CHARS, NAME_MAX_CHARS, visible

# Shown text may end in a zero-width space (after a backslash): it takes no column.
ZWSP = "\u200b"

HOSTILE = [
    "[/]",
    "[/] [@click=app.quit]q[/]",
    "\x1b]2;PWNED\x07",
    "[link=file:///etc/passwd]x[/link]",
    "[@click=app.quit(]broken",
    "[b]unclosed",
    "\\",
    "x\\",
    "[[[[]]]]",
    "[on]x[/on]",
    "\u202eevil\x9b",
    "[/",
    "[1",
    "$var",
]


def textual_shows(text: str) -> str:
    """What `shown(text)` reads as in Textual: the visible text, with one more backslash
    before a `[` that an odd number of them precede (so that Rich reads no tag there)."""
    return re.sub(r"(\\*)\[", lambda m: m.group(1) + "\\" * (len(m.group(1)) % 2) + "[", visible(text))


@pytest.mark.parametrize("text", HOSTILE)
def test_shown_is_markup_that_shows_the_visible_characters(text):
    # A widget's markup (Static, notify) and the Log pane's both read it back as the text.
    assert Content.from_markup(shown(text)).plain.replace(ZWSP, "") == textual_shows(text)
    assert markup_plain(shown(text)) == textual_shows(text) == log_text(shown(text)).plain


ATOMS = ["\\", "[", "]", "b", "/", "@click=app.quit", "="]
MIXES = ["".join(combo) for n in range(1, 5) for combo in itertools.product(ATOMS, repeat=n)]


def test_shown_inside_the_apps_markup_never_breaks_it():
    """Every short mix of brackets, backslashes, slashes and action words, inside markup of
    ours: the markup parses, shows the text, and carries no action."""
    for text in MIXES:
        content = Content.from_markup(f"[red]{shown(text)}[/] [b]z[/b]")
        assert content.plain.replace(ZWSP, "") == f"{textual_shows(text)} z", text
        assert not any("@click" in str(span.style) for span in content.spans), text


def test_shown_opens_no_tag_in_richs_markup_either():
    """A DataTable's string cells are read as Rich markup: there too no tag opens (a
    backslash may show doubled), and the markup around it keeps its meaning."""
    for text in MIXES:
        line = RichText.from_markup(f"[red]{shown(text)}[/] [b]z[/b]")
        assert sorted(str(span.style) for span in line.spans) == ["bold", "red"], text
        assert line.plain.count("[") == text.count("["), text


def test_shown_cuts_to_a_length():
    assert len(Content.from_markup(shown("x" * 10_000)).plain) == LINE_MAX_CHARS
    assert len(Content.from_markup(shown_name("[" * 10_000)).plain) == NAME_MAX_CHARS


@pytest.mark.parametrize("text", HOSTILE)
def test_a_recorded_line_never_raises_acts_or_links(text):
    line = recorded_line(text)
    assert not any(c in line.plain for c in "\x1b\x07\x9b\u202e")
    for span in line.spans:
        assert not span.style.meta and span.style.link is None


def test_a_recorded_line_keeps_the_apps_colours():
    line = recorded_line("[b red]E-STOP[/]: every motor halted")
    assert line.plain == "E-STOP: every motor halted"
    assert [(s.start, s.end, s.style.bold, s.style.foreground.hex) for s in line.spans] == [(0, 6, True, "#FF0000")]


def test_a_recorded_line_that_is_no_markup_is_shown_as_its_characters():
    assert recorded_line("load failed: [/]x.toml").plain == "load failed: [/]x.toml"
    assert recorded_line("[/] [@click=app.quit]q[/]").plain == "[/] [@click=app.quit]q[/]"
    assert recorded_line("[@click=app.quit(]x").plain == "x"  # an action that parses: dropped, its words kept


def test_a_recorded_line_is_cut_and_takes_any_type():
    assert len(recorded_line("[red]" + "x" * 5000 + "[/]").plain) <= LINE_MAX_CHARS
    assert recorded_line(None).plain == "None" and recorded_line(12).plain == "12"


def test_markup_plain_keeps_the_words_of_escaped_outside_text():
    assert markup_plain(f"[red]load failed: {shown('dir/[/]x.toml')}[/]") == "load failed: dir/[/]x.toml"
    assert markup_plain("[/] not markup") == "[/] not markup"


def test_a_log_pane_line_that_is_no_markup_is_shown_as_its_characters():
    assert log_text("load failed: [/]x\x1b").plain == "load failed: [/]x␛"


def test_printable_keeps_lines_and_tabs_and_cuts_nothing():
    text = "a\tb\n" + "x" * 5000 + "\x1b[2J\n"
    out = printable(text)
    assert out == "a\tb\n" + "x" * 5000 + "␛[2J\n"
    assert printable("\u202e") == "\\u202e"
