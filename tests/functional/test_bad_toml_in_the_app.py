"""Hostile TOML loaded in the app (tower bases, programs): refused, shown as text, the app goes on (issue 25).

A file nested 5000 levels deep was a RecursionError; a value like "[/]" in a
file's reason ended the app in MarkupError where the reason was shown.
"""

import pytest
from rich.text import Text
from textual.widgets import Input

from tests.functional.test_hanoi_pane import open_pane

DEEP = "x = " + "[" * 5000 + "]" * 5000 + "\n"


def logged(app, words):
    """Whether a Log pane line (markup) reads `words` once drawn."""
    return any(words in Text.from_markup(line).plain for line in app.activity.lines)


def hostile_files(expected: str, closing_tag_text: str, closing_tag_words: str):
    """Parametrize `text, words`: a file nested 5000 deep (refused as not `expected`), and one whose
    refusal's reason holds a closing tag (`closing_tag_words`)."""
    return pytest.mark.parametrize("text, words", [
        (DEEP, f"nested 5000 levels deep, deeper than 32; expected {expected}"),
        (closing_tag_text, closing_tag_words),
    ], ids=["nested 5000 deep", "a closing tag in the reason"])


@hostile_files("tower bases", '[base1]\nbottom = "[/]"\nmiddle = "[/]"\ntop = "[/]"\n', "got '[/]'")
async def test_bad_bases_files_are_refused_as_plain_text(make_test_app, wait_for, tmp_path, text, words):
    app = make_test_app()
    async with app.run_test(size=(150, 45)) as pilot:
        pane = await open_pane(app, pilot, wait_for)
        before = pane.bases
        path = tmp_path / "bases.toml"
        path.write_text(text)
        app.query_one("#hanoi-bases-path", Input).value = str(path)
        await pilot.click("#hanoi-load")
        await wait_for(pilot, lambda: "The bases are unchanged" in str(app.query_one("#hanoi-message").render()),
                       what="the refusal")
        assert words in str(app.query_one("#hanoi-message").render())
        assert pane.bases == before
        await wait_for(pilot, lambda: logged(app, words), what="the log line")


@hostile_files("a program", 'name = ["[/]"]\n', "name: expected a string, got ['[/]']")
async def test_bad_program_files_are_refused_and_nothing_changes(make_test_app, wait_for, tmp_path, text, words):
    app = make_test_app()
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.robot.latest is not None, what="first snapshot")
        before = app.programs.program
        path = tmp_path / "bad.toml"
        path.write_text(text)
        app.main_screen.load_program_file(str(path))
        await wait_for(pilot, lambda: any("load failed" in line for line in app.activity.lines), what="the refusal")
        assert logged(app, words)
        assert app.programs.program == before and app.is_running
        await pilot.pause()  # the notification and the log line are drawn: no markup error ends the app
        assert app.is_running
