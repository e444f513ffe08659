"""A yes/no question before something is lost (unsaved steps, a replaced program)."""

from __future__ import annotations

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Label

from app.safe_text import shown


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
            with Horizontal(id="prompt-buttons"):
                if self.save:
                    yield Button(f"{self.save} (s)", id="confirm-save", variant="success")
                yield Button(f"{self.yes} (y)", id="confirm-yes", variant="error")
                yield Button(f"{self.no} (n)", id="confirm-no", variant="primary")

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
