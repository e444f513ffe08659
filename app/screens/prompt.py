"""A small modal that asks for one or two values (a path, a port and protocol)."""

from __future__ import annotations

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Input, Label


class PromptScreen(ModalScreen[list[str] | None]):
    """Fields as (label, default); returns the values, or None when cancelled."""

    BINDINGS = [Binding("escape", "cancel", "Cancel")]

    def __init__(self, title: str, fields: list[tuple[str, str]], ok: str = "OK") -> None:
        super().__init__()
        self.title_text = title
        self.fields = fields
        self.ok_label = ok

    def compose(self) -> ComposeResult:
        with Vertical(id="prompt-box"):
            yield Label(self.title_text, id="prompt-title")
            for i, (label, default) in enumerate(self.fields):
                yield Label(label)
                yield Input(default, id=f"prompt-{i}")
            with Horizontal(id="prompt-buttons"):
                yield Button(self.ok_label, id="prompt-ok", variant="primary")
                yield Button("Cancel", id="prompt-cancel")

    def values(self) -> list[str]:
        return [self.query_one(f"#prompt-{i}", Input).value for i in range(len(self.fields))]

    @on(Input.Submitted)
    @on(Button.Pressed, "#prompt-ok")
    def _ok(self) -> None:
        self.dismiss(self.values())

    @on(Button.Pressed, "#prompt-cancel")
    def action_cancel(self) -> None:
        self.dismiss(None)
