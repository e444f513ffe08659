"""`Field`: the panes' text field. `?` is help, never text: no field of a pane takes a `?`
(angles, counts, block counts, file names), and a plain `Input` would swallow the key and
hide Help from the footer. Dialogs keep the plain `Input` (a port URL has `?` in it)."""

from __future__ import annotations

from textual.widgets import Input

HELP_CHARACTER = "?"


class Field(Input):
    def check_consume_key(self, key: str, character: str | None) -> bool:
        """Every printable character but `?`, which goes on to the help binding.

        >>> Field().check_consume_key("question_mark", "?"), Field().check_consume_key("a", "a")
        (False, True)
        """
        return character != HELP_CHARACTER and super().check_consume_key(key, character)
