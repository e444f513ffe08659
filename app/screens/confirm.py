"""A yes/no question before something is lost (unsaved steps, a replaced program)."""

from __future__ import annotations

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Label

from app.safe_text import shown

# The dialog's room for a row of buttons: #prompt-box's 70 columns less its border and padding.
BUTTON_ROW_CELLS = 64
BUTTON_CHROME_CELLS = 5  # a button's border and padding (4), and the gap to the next (1)


def buttons_fit(labels: list[str], room_cells: int = BUTTON_ROW_CELLS) -> bool:
    """Whether the buttons fit side by side; else they stack, one a line, each whole.

    >>> buttons_fit(["Replace (y)", "No (n)"])
    True
    >>> buttons_fit(["Save and start a new program (s)", "Start a new program without saving (y)", "No (n)"])
    False
    """
    return sum(len(label) + BUTTON_CHROME_CELLS for label in labels) <= room_cells


class ConfirmScreen(ModalScreen["bool | str"]):
    """Yes (True) or no (False); with `save`, a third answer "save" (key s): save, then go on."""

    AUTO_FOCUS = "#confirm-no"  # enter keeps the work; losing it takes a deliberate y
    BINDINGS = [
        Binding("y", "answer(True)", "Yes"),
        Binding("n,escape", "answer(False)", "No"),
        Binding("s", "save", "Save first", show=False),
    ]

    def __init__(self, question: str, yes: str = "Yes", no: str = "No", save: str | None = None) -> None:
        super().__init__()
        self.question = question
        self.yes, self.no, self.save = yes, no, save

    def compose(self) -> ComposeResult:
        with Vertical(id="prompt-box"):
            yield Label(shown(self.question), id="prompt-title")  # it may name a file
            labels = [*([f"{self.save} (s)"] if self.save else []), f"{self.yes} (y)", f"{self.no} (n)"]
            # Side by side when they fit; else stacked ("Start a new program without saving"
            # and "No" were cut off the 70-column box, at every terminal size).
            row = Horizontal if buttons_fit(labels) else Vertical
            with row(id="prompt-buttons", classes="" if row is Horizontal else "-stacked"):
                if self.save:
                    yield Button(labels[0], id="confirm-save", variant="success")
                yield Button(labels[-2], id="confirm-yes", variant="error")
                yield Button(labels[-1], id="confirm-no", variant="primary")

    @on(Button.Pressed, "#confirm-yes")
    def _yes(self) -> None:
        self.dismiss(True)

    @on(Button.Pressed, "#confirm-no")
    def _no(self) -> None:
        self.dismiss(False)

    @on(Button.Pressed, "#confirm-save")
    def action_save(self) -> None:
        if self.save:
            self.dismiss("save")

    def action_answer(self, answer: bool) -> None:
        self.dismiss(answer)
