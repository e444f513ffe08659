"""`ProgramPlayer`: plays a teach-pendant program through the `RobotService`.

Play, pause, resume, stop and single-step (run the next step, then pause)
come from the run engine (`rhino.tasks.run`); a program is a plan with one unit a
step. Progress goes to a callback as `PlayerState` (`RunProgress`: step
index, of how many, state), on the player's thread.

>>> from rhino.config import load_default_config
>>> from rhino.controller import open_controller
>>> from rhino.tasks.program import Program, Step
>>> from rhino.tasks.service import RobotService
>>> cfg = load_default_config()
>>> svc = RobotService(open_controller("rhinosim://?clock=fast", "mark4", cfg), cfg, poll_s=0.01)
>>> svc.start()
>>> prog = Program("two", (Step.move({"F": 40}), Step.move({"E": -30})))
>>> player = ProgramPlayer(svc, prog); player.play(); player.wait(timeout=10).state
<RunState.DONE: 'done'>
>>> svc.snapshot().status.counts["F"], svc.snapshot().status.counts["E"]
(40, -30)
>>> svc.close()
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import Future

from rhino.controller.slips import grip_missed
from rhino.tasks.program import Program, Step
from rhino.tasks.run import Action, Runner, RunProgress, SimplePlan, Unit
from rhino.tasks.service import RobotService

# A program run's state is the engine's; `program_name` is its `name`.
PlayerState = RunProgress
GRIP_PHASE = "grip"


def _submit(service: RobotService, step: Step) -> Callable[[], Future]:
    if step.kind == "move":
        return lambda: service.move_to(step.counts_map)
    if step.kind == "grip":
        return service.grip
    if step.kind == "ungrip":
        return service.ungrip
    return service.soft_home


def _only(action: Action) -> Callable[[], Sequence[Action]]:
    return lambda: (action,)


class ProgramUnits(Sequence[Unit]):
    """One unit a step, named as the pendant lists it ("step 2 of 5 (move F=40)"), each made
    when the run comes to it: a list of 97,000 of them took a second on the UI loop at play
    (issue 25), and a run reads them one at a time.

    >>> units = ProgramUnits(None, Program("two", (Step.move({"F": 40}), Step.move({"E": -30}))))
    >>> len(units), units[-1].label, [u.label for u in units][0]
    (2, 'step 2 of 2 (move E=-30)', 'step 1 of 2 (move F=40)')
    """

    def __init__(self, service: RobotService, program: Program) -> None:
        self.service, self.steps = service, program.steps

    def __len__(self) -> int:
        return len(self.steps)

    def __getitem__(self, index):  # an int (a slice gives a list)
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        i = range(len(self.steps))[index]  # IndexError past the end; a negative index counts back
        step = self.steps[i]
        # A grip is named, so its check (did it close on something?) knows which action it follows.
        return Unit(f"step {i + 1} of {len(self.steps)} ({step.describe()})",
                    _only(Action(GRIP_PHASE if step.kind == "grip" else "", _submit(self.service, step))))


def program_units(service: RobotService, program: Program) -> Sequence[Unit]:
    """One unit a step, named as the pendant lists it ("step 2 of 5 (move F=40)")."""
    return ProgramUnits(service, program)


class ProgramPlan(SimplePlan):
    """A program's steps; a grip step that closes on nothing fails the run, unless
    `go_on_after_missed_grip` (the student's choice): then it is noted and said at the end.

    How it knows: the gripper's counts when it stopped (what a real host reads; on a peg
    the fingers stop short of closed, on nothing they close fully, `grip_missed`).
    """

    def __init__(self, name: str, units: Sequence[Unit], service=None, config=None,
                 go_on_after_missed_grip: bool = False,
                 on_note: Callable[[str], None] | None = None) -> None:
        super().__init__(name, units)
        self.service, self.config = service, config
        self.go_on_after_missed_grip = go_on_after_missed_grip
        self.on_note = on_note
        self.missed_grips: list[str] = []

    def start_message(self) -> str:
        return f"playing {self.name}: {len(self.units)} steps"

    def check(self, unit: int, phase: str) -> str | None:
        if phase != GRIP_PHASE or self.service is None or self.config is None:
            return None
        gripper = self.config.gripper
        problem = grip_missed(gripper, self.service.snapshot().status.counts[gripper.motor])
        if problem is None or not self.go_on_after_missed_grip:
            return problem
        note = f"{self.units[unit].label} failed: {problem} (going on, as chosen)"
        self.missed_grips.append(note)
        if self.on_note is not None:
            self.on_note(note)
        return None

    def done_message(self) -> str:
        if self.missed_grips:
            n = len(self.missed_grips)
            return (f"played all {len(self.units)} steps, but {n} grip{'s' * (n > 1)} closed on nothing: "
                    + "; ".join(self.missed_grips))
        return f"done: all {len(self.units)} steps played"


class ProgramPlayer(Runner):
    """Plays `program` once (a new player plays it again)."""

    def __init__(
        self,
        service: RobotService,
        program: Program,
        on_state: Callable[[PlayerState], None] | None = None,
        go_on_after_missed_grip: bool = False,
        on_note: Callable[[str], None] | None = None,
    ) -> None:
        self.program = program
        plan = ProgramPlan(program.name, program_units(service, program), service,
                           getattr(service, "config", None), go_on_after_missed_grip, on_note)
        super().__init__(service, plan, on_state, ready_message="not running: p plays, . steps")

    @property
    def state(self) -> PlayerState:
        return self.progress


__all__ = ["PlayerState", "ProgramPlan", "ProgramPlayer", "program_units"]
