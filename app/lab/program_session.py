"""The program being taught (lab 1): its steps, the copy last saved, its file, the player.

A plain object (no textual). The main screen calls it and shows the result;
the player runs on its own thread and reports through the `on_state` callback
the screen gives it (which posts a message).

>>> s = ProgramSession()
>>> counts = dict.fromkeys("ABCDEF", 0)
>>> s.note_action("grip"); [s.store(counts).kind, s.store(counts).kind]
['grip', 'move']
>>> s.unsaved, len(s.program.steps)
(True, 2)
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import replace
from pathlib import Path

from rhino.model.encoders import JOINT_MOTORS
from rhino.tasks.player import PlayerState, ProgramPlayer
from rhino.tasks.program import Program, Step, load_program, save_program
from rhino.tasks.service import RobotService
from rhino.text import visible_name

FINISHED = ("done", "stopped", "failed")
PROGRAM_SUFFIX = ".toml"


def program_file(text: str, folder: Path | None = None) -> Path:
    """The file a typed name means: as typed, or with `.toml` when only that exists
    (`lab1` finds `lab1.toml`); relative names are in `folder` (the working folder).

    >>> import tempfile; d = Path(tempfile.mkdtemp()); _ = (d / "lab1.toml").write_text("")
    >>> program_file("lab1", d).name, program_file("lab2", d).name, program_file("~/x.toml").is_absolute()
    ('lab1.toml', 'lab2', True)
    """
    path = Path(text.strip()).expanduser()
    if not path.is_absolute() and folder is not None:
        path = folder / path
    with_suffix = path.with_name(path.name + PROGRAM_SUFFIX)
    if not path.exists() and path.suffix != PROGRAM_SUFFIX and with_suffix.is_file():
        return with_suffix
    return path


def program_files(folder: Path) -> list[str]:
    """The program files (TOML) in `folder`, by name; [] when it cannot be read.

    >>> import tempfile; d = Path(tempfile.mkdtemp())
    >>> for n in ("b.toml", "a.toml", "notes.txt"): _ = (d / n).write_text("")
    >>> program_files(d)
    ['a.toml', 'b.toml']
    """
    try:
        return sorted(p.name for p in folder.iterdir() if p.suffix == PROGRAM_SUFFIX and p.is_file())
    except OSError:
        return []


class ProgramSession:
    def __init__(self) -> None:
        self.program = Program("untitled")
        self.saved_program = self.program  # as last saved or loaded: what `unsaved` compares with
        self.path: Path | None = None
        # A gripper action or soft home just done, for enter to store as a step of its own.
        self.pending_step: str | None = None
        self.player: ProgramPlayer | None = None
        self.player_state: PlayerState | None = None
        # A hard home since the last store: enter then stores its zeroed counts, which is said.
        self.homed = False
        # A file being read on its thread (`begin_load`): the program is not to be changed meanwhile.
        self.loading: Path | None = None
        # The student's choice (palette): a grip step that closes on nothing fails the play (the
        # default), or is noted in the Log and the play goes on.
        self.go_on_after_missed_grip = False

    @property
    def unsaved(self) -> bool:
        """Steps that would be lost: the program differs from the last one saved or loaded."""
        return bool(self.program.steps) and self.program != self.saved_program

    def unsaved_text(self) -> str:
        """What would be lost, counted against the copy last saved or loaded.

        >>> s = ProgramSession(); counts = dict.fromkeys("ABCDEF", 0)
        >>> _ = s.store(counts); s.saved_program = s.program; _ = s.store(counts | {"F": 10})
        >>> s.unsaved_text()
        '1 unsaved step'
        >>> s.program = s.program.delete(0); s.unsaved_text()
        '1 unsaved step (1 step of the saved copy deleted)'
        """
        now, saved = Counter(self.program.steps), Counter(self.saved_program.steps)
        added, removed = sum((now - saved).values()), sum((saved - now).values())
        text = f"{added} unsaved step{'s' if added != 1 else ''}" if added else "unsaved changes"
        if removed:
            text += f" ({removed} step{'s' if removed != 1 else ''} of the saved copy deleted)"
        elif not added:
            text += " (steps reordered)"
        return text

    # ------------------------------------------------------------ teaching
    def note_action(self, action: str | None) -> None:
        """What the pendant did last: a storable action (grip, ungrip, soft_home) or None (a jog)."""
        self.pending_step = action
        self.homed = False

    def note_hard_home(self) -> None:
        """A hard home: not a step (as on the pendant); enter after it stores the zeroed counts."""
        self.pending_step, self.homed = None, True

    def same_as_last(self, counts: Mapping[str, int] | None) -> int | None:
        """The number of the last step when enter would store the very same pose again, else None.

        >>> s = ProgramSession(); counts = dict.fromkeys("ABCDEF", 0); _ = s.store(counts)
        >>> s.same_as_last(counts), s.same_as_last(counts | {"F": 10})
        (1, None)
        """
        if self.pending_step is not None or counts is None or not self.program.steps:
            return None
        last = self.program.steps[-1]
        return len(self.program.steps) if last == Step.move({m: counts[m] for m in JOINT_MOTORS}) else None

    def store(self, counts: Mapping[str, int] | None) -> Step | None:
        """Enter in learn mode: store what was done last (a gripper action or soft home),
        or else the joint counts; None when there are no counts yet."""
        if self.pending_step is not None:
            step, self.pending_step = Step(self.pending_step), None
        elif counts is None:
            return None
        else:
            step = Step.move({m: counts[m] for m in JOINT_MOTORS})
        self.program = self.program.append(step)
        return step

    def store_note(self, step: Step, homed: bool) -> str:
        """What enter stored, in words (`homed`: a hard home came just before)."""
        text = f"stored step {len(self.program.steps)}: {step.describe()}"
        if homed and step.kind == "move":
            text += (" (the hard home's zeroed counts: a move back to that pose; "
                     "hard home itself is no step, soft home S is)")
        return text

    def edit(self, action: str, index: int, offset: int, counts: Mapping[str, int]) -> None:
        """delete | move | reteach | insert the step at `index` (RhinoError, and nothing
        changed, when it cannot be done); `counts` are the arm's, for reteach and insert."""
        here = Step.move({m: counts[m] for m in JOINT_MOTORS if m in counts})
        if action == "delete":
            self.program = self.program.delete(index)
        elif action == "move":
            self.program = self.program.move_step(index, offset)
        elif action == "reteach":
            self.program = self.program.replace_step(index, here)
        elif action == "insert":
            self.program = self.program.insert(index, here)

    # ------------------------------------------------------------ files
    def load(self, path: Path) -> Program:
        """Replace the program with the file's (RhinoError, and nothing changed, on a bad file)."""
        return self.loaded(path, load_program(path))

    def begin_load(self, path: Path) -> str:
        """A load starts (the file is read elsewhere): "" or why not (one at a time)."""
        refusal = self.refusal("loading a program")
        if not refusal:
            self.loading = path
        return refusal

    def loaded(self, path: Path, program: Program) -> Program:
        """The file's program replaces this one (the load, if any, is over)."""
        self.program = self.saved_program = program
        self.path, self.player, self.player_state = path, None, None
        self.loading = None
        return program

    def refusal(self, what: str) -> str:
        """Why `what` (a change to the program, a save, a play) may not be done now, or "".

        >>> s = ProgramSession(); s.refusal("deleting a step")
        ''
        >>> _ = s.begin_load(Path("big.toml")); s.refusal("deleting a step")
        'deleting a step refused: big.toml is still loading (wait for it); nothing changed'
        """
        if self.loading is None:
            return ""
        return f"{what} refused: {visible_name(self.loading.name)} is still loading (wait for it); nothing changed"

    def save(self, path: Path) -> Program:
        """Save atomically (RhinoError on failure); an untitled program takes the file's name."""
        named = self.program if self.program.name != "untitled" else replace(self.program, name=path.stem)
        save_program(named, path)
        self.program = self.saved_program = named
        self.path = path
        return named

    def forget(self) -> None:
        """A new, empty program (the caller has asked about unsaved steps)."""
        self.program = self.saved_program = Program("untitled")
        self.path, self.player, self.player_state = None, None, None

    # ------------------------------------------------------------ playing
    def control(self, action: str, service: RobotService, on_state: Callable[[PlayerState], None],
                on_note: Callable[[str], None] | None = None) -> str:
        """play | pause | step | stop; returns a notice when nothing could be done, else "".
        `on_note` (the player's thread) gets each grip that closed on nothing when the play goes on."""
        def new_player() -> ProgramPlayer:
            self.player = ProgramPlayer(service, self.program, on_state, self.go_on_after_missed_grip, on_note)
            return self.player

        player = self.player
        if action == "play":
            if not self.program.steps:
                return "the program is empty: learn some steps first (l, then enter)"
            if player is None or player.state.state in FINISHED:
                player = new_player()
            player.play()
        elif player is None:
            if action == "step" and self.program.steps:
                new_player().step()
        elif action == "pause":
            if player.state.state == "paused":
                player.resume()
            else:
                player.pause()
        elif action == "step":
            if player.state.state in FINISHED:
                player = new_player()
            player.step()
        elif action == "stop":
            player.stop()
        return ""

    def stop_player(self) -> None:
        if self.player is not None:
            self.player.stop()
