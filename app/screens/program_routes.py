"""The main screen's program files (lab 1): load, save, a new program, and the
question about unsaved steps before any of them (a mixin).

A file is read and checked on a thread of its own (`load_program_file`): a
legal one (up to 4 MiB, ~190,000 steps) takes seconds of parsing, which would
hold the UI loop (issue 25). Meanwhile the pane says "loading", and changes
to the program, saving, playing and another load are refused with a message
(`refused_while_loading`); the parsed program comes back as `ProgramLoaded`.
"""

from __future__ import annotations

import contextlib
import gc
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

from app.lab.program_session import PROGRAM_SUFFIX, ProgramSession, program_file
from app.lab.replay_feeds import program_listing
from app.panes.pendant import ProgramList
from app.safe_text import shown
from app.screens.confirm import ConfirmScreen
from app.screens.messages import ProgramLoaded
from app.screens.prompt import PromptScreen
from rhino.errors import RhinoError
from rhino.files import format_bytes
from rhino.tasks.program import load_program, program_to_toml

if TYPE_CHECKING:
    from app.lab.robot_link import RobotLink

PARSE_SWITCH_INTERVAL_S = 0.001


@contextlib.contextmanager
def long_lived_objects() -> Iterator[None]:
    """Make objects that will live long (a program of 190,000 steps) without a pause.

    Python's full garbage collection holds every thread while it walks every object:
    the parse's burst of allocations set off two of ~100 ms each (the e-stop's thread
    waited too), and the program's objects would make each later one longer. So none
    runs meanwhile, and what was made is frozen (`gc.freeze`: later collections skip
    it; it is freed when unused, as ever, unless it is in a reference cycle).
    """
    enabled, interval_s = gc.isenabled(), sys.getswitchinterval()
    gc.disable()
    # The parse is pure Python: every other thread (the e-stop's) waits for it to give up
    # the interpreter, which it is made to do 5 times as often as the default 5 ms.
    sys.setswitchinterval(min(interval_s, PARSE_SWITCH_INTERVAL_S))
    try:
        yield
    finally:
        sys.setswitchinterval(interval_s)
        gc.freeze()
        if enabled:
            gc.enable()


class ProgramFileRoutes:
    """For `MainScreen`: the program's files and edits. Reads only what it declares, and textual's
    `Screen` (`app`, `notify`, `post_message`). (Plain `on_` handlers: `@on` is not seen on a mixin.)"""

    programs: ProgramSession
    robot: RobotLink
    log_line: Callable[..., None]
    show_program: Callable[..., None]
    show_loading: Callable[[str], None]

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

    def refused_while_loading(self, what: str) -> bool:
        """True (and said) when a program file is still loading: `what` is not done."""
        refusal = self.programs.refusal(what)
        if refusal:
            self.notify(shown(refusal), severity="warning")
            self.log_line(f"[yellow]{shown(refusal)}[/]")
        return bool(refusal)

    def load_program_file(self, path_text: str) -> None:
        """Read the file on a thread; the UI goes on, and shows the program when it is read."""
        path = program_file(path_text, Path.cwd())
        refusal = self.programs.begin_load(path)
        if refusal:
            self.notify(shown(refusal), severity="warning")
            return
        try:
            size = f" ({format_bytes(path.stat().st_size)})"
        except OSError:
            size = ""  # the reader says what is wrong with it
        self.show_loading(f"loading {path.name}{size}…")
        threading.Thread(target=self._read_program, args=(path,), name="program-load", daemon=True).start()

    def _read_program(self, path: Path) -> None:
        """On the load's thread: parse and check, then hand the program (or the problem) over."""
        try:
            with long_lived_objects():
                program = load_program(path)
                listing = program_listing(program)
                program_to_toml(program)  # each step's text made here, so a save on the loop is quick
        except RhinoError as exc:
            self.post_message(ProgramLoaded(path, None, None, str(exc)))
        except Exception as exc:  # noqa: BLE001 - MemoryError and the like: said, and the load ends
            self.post_message(ProgramLoaded(path, None, None, f"cannot read {path}: {type(exc).__name__}: {exc}"))
        else:
            self.post_message(ProgramLoaded(path, program, listing))

    def on_program_loaded(self, message: ProgramLoaded) -> None:
        """The load's thread is done (a plain `on_` handler: `@on` is not seen on a mixin)."""
        if message.program is None:
            self.programs.loading = None
            self.notify(f"{shown(message.problem)}. Nothing was changed.", severity="error", timeout=10)
            self.log_line(f"[red]load failed: {shown(message.problem)}[/]")
            self.show_program()
            return
        program = self.programs.loaded(message.path, message.program)
        self.show_program(listing=message.listing)
        self.log_line(f"loaded {shown(message.path)} ({len(program.steps)} steps)")

    def save_program_file(self, path_text: str) -> bool:
        """Save; False (and said) when it failed."""
        if self.refused_while_loading("saving the program"):
            return False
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
        if self.refused_while_loading("a new program"):
            return

        def forget() -> None:
            self.programs.forget()
            self.show_program()

        self.unless_unsaved(forget, "Start a new program")

    def on_program_list_edit(self, message: ProgramList.Edit) -> None:
        self.edit_program(message.action, message.index, message.offset)

    def edit_program(self, action: str, index: int, offset: int = 0) -> None:
        if self.refused_while_loading(f"program {action}"):
            return
        try:
            self.programs.edit(action, index, offset, self.robot.current_counts() or {})
        except RhinoError as exc:
            self.notify(shown(exc), severity="warning")
            return
        self.log_line(f"program: {action} step {index + 1}")
        self.show_program()
