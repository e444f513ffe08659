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

from collections.abc import Callable, Mapping
from dataclasses import replace
from pathlib import Path

from rhino.model.encoders import JOINT_MOTORS
from rhino.tasks.player import PlayerState, ProgramPlayer
from rhino.tasks.program import Program, Step, load_program, save_program
from rhino.tasks.service import RobotService

FINISHED = ("done", "stopped", "failed")


class ProgramSession:
    def __init__(self) -> None:
        self.program = Program("untitled")
        self.saved_program = self.program  # as last saved or loaded: what `unsaved` compares with
        self.path: Path | None = None
        # A gripper action or soft home just done, for enter to store as a step of its own.
        self.pending_step: str | None = None
        self.player: ProgramPlayer | None = None
        self.player_state: PlayerState | None = None

    @property
    def unsaved(self) -> bool:
        """Steps that would be lost: the program differs from the last one saved or loaded."""
        return bool(self.program.steps) and self.program != self.saved_program

    # ------------------------------------------------------------ teaching
    def note_action(self, action: str | None) -> None:
        """What the pendant did last: a storable action (grip, ungrip, soft_home) or None (a jog)."""
        self.pending_step = action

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
        program = load_program(path)
        self.program = self.saved_program = program
        self.path, self.player, self.player_state = path, None, None
        return program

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
    def control(self, action: str, service: RobotService, on_state: Callable[[PlayerState], None]) -> str:
        """play | pause | step | stop; returns a notice when nothing could be done, else ""."""
        def new_player() -> ProgramPlayer:
            self.player = ProgramPlayer(service, self.program, on_state)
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
