"""A small modal that asks for one or two values (a path, a port and protocol).

With `files_in` (a folder), the first field is a program file name: the program files
there are listed, the name completes as you type (`lab` shows `lab1.toml`), and tab
takes the completion (without one, tab moves on as usual).
"""

from __future__ import annotations

from pathlib import Path

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.suggester import Suggester
from textual.widgets import Button, Input, Label

from app.lab.program_session import program_files
from app.safe_text import shown, shown_name

LISTED_FILES = 12  # more would push the buttons off a small terminal


class ProgramFileSuggester(Suggester):
    """Completes a typed name to a program file in its folder (relative names: in `folder`)."""

    def __init__(self, folder: Path) -> None:
        super().__init__(use_cache=False, case_sensitive=True)
        self.folder = folder

    async def get_suggestion(self, value: str) -> str | None:
        return complete_program_file(value, self.folder)


def complete_program_file(value: str, folder: Path) -> str | None:
    """The first program file whose name starts with what is typed after the last `/`.

    >>> import tempfile; d = Path(tempfile.mkdtemp())
    >>> for n in ("lab1.toml", "lab2.toml"): _ = (d / n).write_text("")
    >>> complete_program_file("lab", d), complete_program_file("lab2", d), complete_program_file("x", d)
    ('lab1.toml', 'lab2.toml', None)
    """
    head, _, name = value.rpartition("/")
    where = Path(head or ".").expanduser() if head else Path(".")
    where = where if where.is_absolute() else folder / where
    match = next((f for f in program_files(where) if f.startswith(name) and f != name), None)
    return None if match is None else (f"{head}/{match}" if head else match)


class PromptScreen(ModalScreen[list[str] | None]):
    """Fields as (label, default); returns the values, or None when cancelled."""

    BINDINGS = [
        Binding("escape", "cancel", "Cancel"),
        Binding("tab", "complete", "Complete", show=False),
    ]

    def __init__(self, title: str, fields: list[tuple[str, str]], ok: str = "OK",
                 files_in: Path | None = None) -> None:
        super().__init__()
        self.title_text = title
        self.fields = fields
        self.ok_label = ok
        self.files_in = files_in

    def compose(self) -> ComposeResult:
        with Vertical(id="prompt-box"):
            yield Label(shown(self.title_text), id="prompt-title")  # it names the folder
            for i, (label, default) in enumerate(self.fields):
                yield Label(shown(label))
                suggester = ProgramFileSuggester(self.files_in) if self.files_in and i == 0 else None
                yield Input(default, id=f"prompt-{i}", suggester=suggester)
            if self.files_in is not None:
                yield Label(self._files_text(), id="prompt-files")
            with Horizontal(id="prompt-buttons"):
                yield Button(self.ok_label, id="prompt-ok", variant="primary")
                yield Button("Cancel", id="prompt-cancel")

    def _files_text(self) -> str:
        assert self.files_in is not None
        names = program_files(self.files_in)
        if not names:
            return f"no program files (.toml) in {shown(self.files_in)}"
        more = f" (and {len(names) - LISTED_FILES} more)" if len(names) > LISTED_FILES else ""
        return "program files here: " + "  ".join(shown_name(n) for n in names[:LISTED_FILES]) + more + "  (tab completes)"

    def values(self) -> list[str]:
        return [self.query_one(f"#prompt-{i}", Input).value for i in range(len(self.fields))]

    def action_complete(self) -> None:
        """Tab: take the field's completion, if it shows one; else the next field."""
        field = self.focused
        if isinstance(field, Input) and field._suggestion and field._suggestion != field.value:
            field.value = field._suggestion
            field.cursor_position = len(field.value)
            return
        self.focus_next()

    @on(Input.Submitted)
    @on(Button.Pressed, "#prompt-ok")
    def _ok(self) -> None:
        self.dismiss(self.values())

    @on(Button.Pressed, "#prompt-cancel")
    def action_cancel(self) -> None:
        self.dismiss(None)
