"""The main screen's program files (lab 1): load, save, a new program, and the
question about unsaved steps before any of them (a mixin).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from app.program_session import PROGRAM_SUFFIX, program_file
from app.safe_text import shown
from app.screens.confirm import ConfirmScreen
from app.screens.prompt import PromptScreen
from rhino.errors import RhinoError


class ProgramFileRoutes:
    """For `MainScreen`: uses its program session (`programs`), `show_program`, `log_line`."""

    def unless_unsaved(self, then: Callable[[], object], what: str) -> None:
        """Run `then()` now, or after the user agrees to lose the unsaved steps."""
        if not self.programs.unsaved:
            then()
            return
        question = f"The program has {self.programs.unsaved_text()}. {what} anyway?"
        save_label = f"Save and {what[0].lower()}{what[1:]}"

        def answered(answer: bool | str | None) -> None:
            if answer == "save":
                self.save_then(then)
            elif answer is True:
                then()

        self.app.push_screen(ConfirmScreen(question, yes=f"{what} without saving", save=save_label), answered)

    def save_then(self, then: Callable[[], object]) -> None:
        """Save the program (to its file, or one the user names), then `then()` if it saved."""
        if self.programs.path is not None:
            if self.save_program_file(str(self.programs.path)):
                then()
            return
        folder = Path.cwd()
        self.app.push_screen(
            PromptScreen(f"Save the program (TOML); relative paths are in {folder}",
                         [("file", "program.toml")], "Save", files_in=folder),
            lambda v: v and self.save_program_file(v[0]) and then(),
        )

    def load_program_file(self, path_text: str) -> None:
        path = program_file(path_text, Path.cwd())
        try:
            program = self.programs.load(path)
        except RhinoError as exc:
            self.notify(f"{shown(exc)}. Nothing was changed.", severity="error", timeout=10)
            self.log_line(f"[red]load failed: {shown(exc)}[/]")
            return
        self.log_line(f"loaded {shown(path)} ({len(program.steps)} steps)")
        self.show_program()

    def save_program_file(self, path_text: str) -> bool:
        """Save; False (and said) when it failed."""
        path = Path(path_text).expanduser()
        if path.suffix == "" and path.name:
            path = path.with_name(path.name + PROGRAM_SUFFIX)  # `lab1` saves lab1.toml, as load finds it
        try:
            program = self.programs.save(path)
        except RhinoError as exc:
            self.notify(shown(exc), severity="error", timeout=10)
            self.log_line(f"[red]save failed: {shown(exc)}[/]")
            return False
        self.show_program()
        self.log_line(f"saved {shown(path)} ({len(program.steps)} steps)")
        self.notify(f"saved {shown(path)}")
        return True

    def new_program(self) -> None:
        def forget() -> None:
            self.programs.forget()
            self.show_program()

        self.unless_unsaved(forget, "Start a new program")
