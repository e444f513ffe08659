"""`HanoiRunner`: carries out a Tower of Hanoi plan on the `RobotService`.

A Hanoi run is a plan for the run engine (`rhino.tasks.run`) with one unit a move:
approach above the source, descend, grip, lift, carry above the destination,
descend, release, lift; the gripper opened first and soft home at the end.
Pause (after the current motion), resume and stop (halts the motion now;
nothing more is sent) are the engine's. Progress goes to a callback as
`HanoiRunState` ("move k of 2^n - 1"), on the runner's thread. Every grip is
checked by the gripper's counts (`grip_missed`: fingers closed fully met
nothing), what a real host knows; on the simulator the ground truth is
checked too, as it goes: a grip that holds no block (or the wrong one), or a
broken rule, ends the run with a message naming the move and why. A run is
"done" with the tower standing only when the simulator's towers are
complete; without a simulator its done message says the towers were not
verified.

>>> from rhino.config import load_default_config
>>> from rhino.controller import open_controller
>>> from rhino.tasks.hanoi_bases import default_bases, resolve_positions
>>> from rhino.tasks.service import RobotService
>>> cfg = load_default_config()
>>> svc = RobotService(open_controller("rhinosim://?clock=fast", "mark3", cfg), cfg, poll_s=0.01)
>>> svc.start()
>>> runner = HanoiRunner(svc, resolve_positions(default_bases(cfg.scene), cfg, 3), 3, 1, 3)
>>> runner.start(); runner.wait(timeout=60).message
'done: 7 moves, the tower stands at base 3'
>>> svc.close()
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from rhino.controller.slips import grip_missed
from rhino.tasks.hanoi import (
    HanoiMove,
    Towers,
    apply_move,
    initial_towers,
    is_complete,
    solve,
    solve_from,
    towers_from_blocks,
)
from rhino.tasks.hanoi_bases import HanoiPositions
from rhino.tasks.run import Action, Runner, RunProgress, RunState, Unit
from rhino.tasks.service import RobotService
from rhino.topics.messages import ProgramRun

PROGRAM_NAME = "hanoi"


@dataclass(frozen=True)
class HanoiRunState:
    """Where a run is. `moves_done` moves are finished; the one running is `moves_done + 1`."""

    block_count: int
    start_base: int
    destination_base: int
    progress: RunProgress
    towers: Towers  # as the plan has them after the finished moves

    @property
    def moves_done(self) -> int:
        return self.progress.index

    @property
    def total(self) -> int:
        return self.progress.total

    @property
    def state(self) -> RunState:
        return self.progress.state

    @property
    def phase(self) -> str:
        """What the arm is doing in the current move ("" between moves)."""
        return self.progress.phase

    @property
    def message(self) -> str:
        return self.progress.message

    @property
    def fraction(self) -> float:
        return self.progress.fraction

    @property
    def finished(self) -> bool:
        return self.progress.finished

    def program_run(self) -> ProgramRun:
        """The `/rhino/program` message for this state (what the recording keeps)."""
        return self.progress.program_run()


class HanoiPlan:
    """The moves of `solve(n, start, destination)` as run-engine units, checked on the simulator.

    With `towers` (the blocks as they stand, e.g. after a stopped run) the moves are
    `solve_from(towers, destination)` instead, and `block_count` is theirs."""

    name = PROGRAM_NAME

    def __init__(self, service: RobotService, positions: HanoiPositions, block_count: int,
                 start_base: int, destination_base: int, towers: Towers | None = None) -> None:
        self.service = service
        self.positions = positions
        self.start_base = start_base
        self.destination_base = destination_base
        self.from_state = towers is not None
        if towers is None:
            self.block_count = block_count
            self.moves: tuple[HanoiMove, ...] = solve(block_count, start_base, destination_base)
            self.towers = initial_towers(block_count, start_base)
        else:
            self.moves = solve_from(towers, destination_base)
            self.block_count, self.towers = sum(map(len, towers)), towers
        self.simulator = getattr(service.controller, "simulator", None)
        self._violations_seen = 0
        total = len(self.moves)
        self.units: Sequence[Unit] = [
            Unit(f"move {m.number} of {total} (block {m.block} from base {m.from_base} to base {m.to_base})",
                 functools.partial(self._actions, m))
            for m in self.moves
        ]

    # ------------------------------------------------------------ the simulator's view
    def _truth(self):
        return self.simulator.ground_truth() if self.simulator is not None else None

    def _sim_towers(self):
        scene = self.service.config.scene
        return towers_from_blocks(self._truth().blocks, scene.tower_bases_world_cm, scene.base_tolerance_cm)

    # ------------------------------------------------------------ the plan
    def check_start(self) -> str | None:
        if self.simulator is None:
            return None
        towers, astray = self._sim_towers()
        if towers != self.towers or astray:
            where = ", ".join(f"base {i + 1}: {list(t)}" for i, t in enumerate(towers))
            expected = (f"as they stood: {[list(t) for t in self.towers]}" if self.from_state
                        else f"blocks {self.block_count}..1 at base {self.start_base}")
            return (f"the simulator's tower blocks stand at {where}"
                    f"{f'; {list(astray)} at no base' if astray else ''}; expected {expected}")
        self.simulator.start_hanoi()
        self._violations_seen = len(self._truth().violations)
        return None

    def start_message(self) -> str:
        return f"starting: {len(self.moves)} moves {self.origin()} to base {self.destination_base}"

    def origin(self) -> str:
        """Where the plan starts, in words."""
        return "from the towers as they stand" if self.from_state else f"from base {self.start_base}"

    def opening(self) -> Sequence[Action]:
        return [Action("open gripper", self.service.ungrip, "before move 1 (opening the gripper)")]

    def _actions(self, move: HanoiMove) -> list[Action]:
        p, svc = self.positions, self.service
        src, dst = move.from_base - 1, move.to_base - 1
        src_level = len(self.towers[src])
        dst_level = len(self.towers[dst]) + 1
        return [
            Action("approach", lambda: svc.move_to(p.clear[src])),
            Action("descend", lambda: svc.move_to(p.grip[src][src_level - 1])),
            Action("grip", svc.grip),
            Action("lift", lambda: svc.move_to(p.clear[src])),
            Action("carry", lambda: svc.move_to(p.clear[dst])),
            Action("descend to place", lambda: svc.move_to(p.place[dst][dst_level - 1])),
            Action("release", svc.ungrip),
            Action("lift away", lambda: svc.move_to(p.clear[dst])),
        ]

    def _grip_missed(self) -> str | None:
        """What the gripper's counts say of the grip (the host's check), or None: it stopped on a peg."""
        gripper = self.service.config.gripper
        return grip_missed(gripper, self.service.snapshot().status.counts[gripper.motor])

    def check(self, unit: int, phase: str) -> str | None:
        """What went wrong in this phase of move `unit` (the gripper's counts; the simulator's truth), or None."""
        truth = self._truth()
        if truth is None:
            return self._grip_missed() if phase == "grip" else None
        move = self.moves[unit]
        if phase == "grip":
            held = next((b for b in truth.blocks if b.held), None)
            if held is None:
                return "the grip closed on nothing: no block is held"
            if held.lab_number != move.block:
                return f"the gripper holds {held.block_id}, not block {move.block}"
            if (missed := self._grip_missed()) is not None:
                return missed
        if phase == "release" and truth.held_block is not None:
            return f"the gripper opened but still holds {truth.held_block}"
        seen, self._violations_seen = self._violations_seen, len(truth.violations)
        if len(truth.violations) > seen:
            return truth.violations[-1].message
        return None

    def unit_done(self, unit: int) -> None:
        self.towers = apply_move(self.towers, self.moves[unit])

    def closing(self) -> Sequence[Action]:
        return [Action("soft home", self.service.soft_home, f"all {len(self.moves)} moves made: soft home")]

    def check_end(self) -> str | None:
        if self.simulator is None:
            return None
        towers, astray = self._sim_towers()
        if not is_complete(towers, self.block_count, self.destination_base) or astray:
            return (f"after {len(self.moves)} moves the simulator's towers are {[list(t) for t in towers]}, "
                    f"not the whole tower at base {self.destination_base}")
        return None

    def done_message(self) -> str:
        """Said only after `check_end`: the tower stands only where the simulator's world was checked."""
        if self.simulator is None:
            return (f"done: {len(self.moves)} moves made to base {self.destination_base}; "
                    "the towers are not verified (no simulator, and no camera check)")
        return f"done: {len(self.moves)} moves, the tower stands at base {self.destination_base}"

    def close(self) -> None:
        if self.simulator is not None:
            self.simulator.stop_hanoi()


class HanoiRunner:
    """A Hanoi run on the run engine, reported as `HanoiRunState`."""

    def __init__(
        self,
        service: RobotService,
        positions: HanoiPositions,
        block_count: int,
        start_base: int,
        destination_base: int,
        on_state: Callable[[HanoiRunState], None] | None = None,
        towers: Towers | None = None,
    ) -> None:
        """`towers`: start from the blocks as they stand (see `HanoiPlan`), not a fresh tower."""
        self._plan = HanoiPlan(service, positions, block_count, start_base, destination_base, towers)
        self.plan: tuple[HanoiMove, ...] = self._plan.moves
        self.on_state = on_state
        ready = f"ready: {len(self.plan)} moves {self._plan.origin()} to base {destination_base}"
        self._runner = Runner(service, self._plan, self._progressed, ready_message=ready)

    def _progressed(self, progress: RunProgress) -> None:
        if self.on_state is not None:
            self.on_state(self._state_of(progress))

    def _state_of(self, progress: RunProgress) -> HanoiRunState:
        p = self._plan
        return HanoiRunState(p.block_count, p.start_base, p.destination_base, progress, p.towers)

    # ------------------------------------------------------------ control (the engine's)
    def start(self) -> None:
        self._runner.play()

    def pause(self) -> None:
        """Pause after the current motion (a held block stays held)."""
        self._runner.pause()

    def resume(self) -> None:
        self._runner.resume()

    @property
    def pause_pending(self) -> bool:
        """Pause was asked for; the run pauses once the current motion ends."""
        return self._runner.pause_pending

    @property
    def stop_pending(self) -> bool:
        """Stop was asked for; the run ends once the halted motion is reported."""
        return self._runner.stop_pending

    def stop(self) -> None:
        """Stop now: the current motion is halted, nothing more is sent."""
        self._runner.stop()

    def wait(self, timeout: float | None = None) -> HanoiRunState:
        return self._state_of(self._runner.wait(timeout))

    @property
    def state(self) -> HanoiRunState:
        return self._state_of(self._runner.progress)


__all__ = ["PROGRAM_NAME", "HanoiPlan", "HanoiRunState", "HanoiRunner"]
