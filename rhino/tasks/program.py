"""Teach-pendant programs (lab 1): steps of encoder counts, grips and soft home.

A program is a tuple of steps; editing returns a new program. Programs are
saved as human-readable TOML, atomically:

    name = "stack one block"
    [[step]]
    kind = "move"
    counts = { B = 0, C = 0, D = -120, E = 200, F = 310 }
    [[step]]
    kind = "grip"

>>> p = Program("demo").append(Step.move({"B": 0, "C": 0, "D": 0, "E": 10, "F": 0}))
>>> p = p.append(Step.grip()).append(Step.soft_home())
>>> [s.describe() for s in p.steps]
['move B=0 C=0 D=0 E=10 F=0', 'close gripper', 'soft home']
>>> parse_program(program_to_toml(p)) == p
True
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

from rhino.config.motors import JOINT_MOTORS
from rhino.errors import RhinoError
from rhino.files import parse_toml, read_text_file, save_text_file, toml_string

STEP_KINDS = ("move", "grip", "ungrip", "soft_home")


class ProgramError(RhinoError):
    """A program file that cannot be read, or an edit that makes no sense."""


@dataclass(frozen=True)
class Step:
    """One step: a move to absolute counts of B..F, a gripper action, or soft home."""

    kind: str
    counts: tuple[tuple[str, int], ...] = ()

    @staticmethod
    def move(counts: Mapping[str, int]) -> Step:
        return Step("move", tuple((m, int(counts[m])) for m in JOINT_MOTORS if m in counts))

    @staticmethod
    def grip() -> Step:
        return Step("grip")

    @staticmethod
    def ungrip() -> Step:
        return Step("ungrip")

    @staticmethod
    def soft_home() -> Step:
        return Step("soft_home")

    @property
    def counts_map(self) -> dict[str, int]:
        return dict(self.counts)

    def describe(self) -> str:
        """The step in words, as the program list and the run listing show it (made once:
        a 97,000-step program's listing is remade at each edit)."""
        return self._description

    @cached_property
    def toml_text(self) -> str:
        """The step's `[[step]]` table in a program file, with the blank line before it (made
        once, like `describe`: the load's thread makes them, so a save does not)."""
        text = f'\n[[step]]\nkind = "{self.kind}"'
        if self.kind == "move":
            text += "\ncounts = { " + ", ".join(f"{m} = {n}" for m, n in self.counts) + " }"
        return text

    @cached_property
    def _description(self) -> str:
        if self.kind == "move":
            return "move " + " ".join(f"{m}={n}" for m, n in self.counts)
        return {"grip": "close gripper", "ungrip": "open gripper", "soft_home": "soft home"}[self.kind]


@dataclass(frozen=True)
class Program:
    name: str
    steps: tuple[Step, ...] = field(default=())

    def append(self, step: Step) -> Program:
        return replace(self, steps=(*self.steps, step))

    def _check(self, index: int) -> None:
        if not 0 <= index < len(self.steps):
            raise ProgramError(f"no step {index + 1}: the program has {len(self.steps)} steps")

    def insert(self, index: int, step: Step) -> Program:
        """Insert before step `index` (0-based); index == len appends."""
        if not 0 <= index <= len(self.steps):
            raise ProgramError(f"cannot insert at {index + 1}: the program has {len(self.steps)} steps")
        return replace(self, steps=(*self.steps[:index], step, *self.steps[index:]))

    def delete(self, index: int) -> Program:
        self._check(index)
        return replace(self, steps=self.steps[:index] + self.steps[index + 1 :])

    def replace_step(self, index: int, step: Step) -> Program:
        """Re-teach: put `step` in place of step `index`."""
        self._check(index)
        steps = list(self.steps)
        steps[index] = step
        return replace(self, steps=tuple(steps))

    def move_step(self, index: int, offset: int) -> Program:
        """Move step `index` up (offset -1) or down (+1); clamped at the ends."""
        self._check(index)
        target = max(0, min(len(self.steps) - 1, index + offset))
        steps = list(self.steps)
        steps.insert(target, steps.pop(index))
        return replace(self, steps=tuple(steps))


def program_to_toml(program: Program) -> str:
    lines = [
        "# A rhino-lab teach-pendant program: steps run in order.",
        "# kind = move (absolute encoder counts B..F), grip, ungrip or soft_home.",
        f"name = {toml_string(program.name)}",
    ]
    lines += (step.toml_text for step in program.steps)
    return "\n".join(lines) + "\n"


def parse_program(text: str, source: str = "<program>") -> Program:
    """Read a program; errors name the file, the step and what was expected."""
    data = parse_toml(text, source, "a program of [[step]] tables", ProgramError)
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise ProgramError(f"{source}: name: expected a string, got {name!r}")
    raw_steps = data.get("step", [])
    if not isinstance(raw_steps, list):
        raise ProgramError(f"{source}: step: expected [[step]] tables, got {raw_steps!r}")
    steps = []
    for number, raw in enumerate(raw_steps, start=1):
        where = f"{source}: step {number}"
        if not isinstance(raw, dict):
            raise ProgramError(f"{where}: expected a [[step]] table")
        kind = raw.get("kind")
        if kind not in STEP_KINDS:
            raise ProgramError(f"{where}: kind: expected one of {', '.join(STEP_KINDS)}, got {kind!r}")
        if kind != "move":
            if "counts" in raw:
                raise ProgramError(f"{where}: a {kind} step takes no counts")
            steps.append(Step(kind))
            continue
        counts = raw.get("counts")
        if not isinstance(counts, dict) or not counts:
            raise ProgramError(f"{where}: counts: expected a table like {{ B = 0, C = 10 }}, got {counts!r}")
        for motor, value in counts.items():
            if motor not in JOINT_MOTORS:
                raise ProgramError(f"{where}: counts.{motor}: expected a motor letter B..F")
            if isinstance(value, bool) or not isinstance(value, int):
                raise ProgramError(f"{where}: counts.{motor}: expected a whole number of counts, got {value!r}")
        steps.append(Step.move(counts))
    return Program(name=name, steps=tuple(steps))


def load_program(path: str | Path) -> Program:
    text = read_text_file(path, "the program", "a TOML program", ProgramError)
    return parse_program(text, Path(path).name)


def save_program(program: Program, path: str | Path) -> None:
    """Save atomically: the old file stays whole until the new one is complete."""
    save_text_file(path, program_to_toml(program), "the program", ProgramError)
