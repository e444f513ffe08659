"""`Field`: the panes' text field. `?` is help, never text: no field of a pane takes a `?`
(angles, counts, block counts, file names), and a plain `Input` would swallow the key and
hide Help from the footer. Dialogs keep the plain `Input` (a port URL has `?` in it)."""

from __future__ import annotations

from textual import events
from textual.widgets import Input

HELP_CHARACTER = "?"


class Field(Input):
    def check_consume_key(self, key: str, character: str | None) -> bool:
        """Every printable character but `?`, which goes on to the help binding.

        >>> Field().check_consume_key("question_mark", "?"), Field().check_consume_key("a", "a")
        (False, True)
        """
        return character != HELP_CHARACTER and super().check_consume_key(key, character)


NUMBER_CHARACTERS = frozenset("0123456789.+-eE")  # what rhino.numbers.parse_decimal reads


class NumberField(Field):
    """A field for one number: a screen's command letters (`commands`) that cannot be part of
    a number go on to their bindings instead of into the text (`o` in the world wizard's
    x_w field chose the model to save, not typed "o" there). Any other character is typed,
    and the screen's check says what is wrong with it ("'abc' is not a number").

    >>> f = NumberField(commands="or")
    >>> [f.check_consume_key(k, k) for k in ("o", "r", "x", "5", "e")]
    [False, False, True, True, True]
    """

    def __init__(self, *args, commands: str = "", **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.commands = frozenset(commands) - NUMBER_CHARACTERS

    def check_consume_key(self, key: str, character: str | None) -> bool:
        if character is not None and character in self.commands:
            return False
        return super().check_consume_key(key, character)

    async def _on_key(self, event: events.Key) -> None:
        # The focused field sees a key before the screen's bindings: a command letter skips
        # Input's handler (which would type it) and bubbles on to the app, which runs its binding.
        if event.character is not None and event.character in self.commands:
            event.prevent_default()
