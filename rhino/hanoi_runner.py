"""`HanoiRunner`: carries out a Tower of Hanoi plan on the `RobotService`.

Each move is: approach above the source, descend, grip, lift, carry above the
destination, descend, release, lift; soft home at the end. Pause (after the
current motion), resume and stop (halts the motion now; nothing more is sent).
Progress goes to a callback as `HanoiRunState` ("move k of 2^n - 1"), on the
runner's thread. On the simulator the ground truth is checked as it goes: a
grip that holds no block (or the wrong one), or a broken rule, ends the run
with a message naming the move and why.

>>> from rhino.config import load_default_config
>>> from rhino.controller import open_controller
>>> from rhino.hanoi_bases import default_bases, resolve_positions
>>> from rhino.service import RobotService
>>> cfg = load_default_config()
>>> svc = RobotService(open_controller("rhinosim://?clock=fast", "mark3", cfg), cfg, poll_s=0.01)
>>> svc.start()
>>> runner = HanoiRunner(svc, resolve_positions(default_bases(cfg.scene), cfg, 3), 3, 1, 3)
>>> runner.start(); runner.wait(timeout=60).message
'done: 7 moves, the tower stands at base 3'
>>> svc.close()
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass

from rhino.hanoi import (
    HanoiMove,
    Towers,
    apply_move,
    initial_towers,
    is_complete,
    solve,
    towers_from_blocks,
)
from rhino.hanoi_bases import HanoiPositions
from rhino.messages import ProgramRun
from rhino.service import RobotService

PROGRAM_NAME = "hanoi"
FINISHED = ("done", "stopped", "failed")
_EVENTS = {"running": "step", "done": "end", "stopped": "abort", "failed": "error", "paused": "pause"}


@dataclass(frozen=True)
class HanoiRunState:
    """Where a run is. `moves_done` moves are finished; the one running is `moves_done + 1`."""

    block_count: int
    start_base: int
    destination_base: int
    moves_done: int
    total: int
    state: str  # idle | running | paused | stopped | done | failed
    phase: str  # what the arm is doing in the current move ("" between moves)
    message: str
    towers: Towers  # as the plan has them after the finished moves

    @property
    def fraction(self) -> float:
        return min(1.0, self.moves_done / self.total) if self.total else 1.0

    @property
    def finished(self) -> bool:
        return self.state in FINISHED

    def program_run(self) -> ProgramRun:
        """The `/rhino/program` message for this state (what the recording keeps)."""
        event = "start" if self.state == "running" and self.phase == "start" else _EVENTS.get(self.state, self.state)
        return ProgramRun(PROGRAM_NAME, event, self.moves_done, self.total, self.message)


class HanoiRunner:
    def __init__(
        self,
        service: RobotService,
        positions: HanoiPositions,
        block_count: int,
        start_base: int,
        destination_base: int,
        on_state: Callable[[HanoiRunState], None] | None = None,
    ) -> None:
        self.service = service
        self.positions = positions
        self.block_count = block_count
        self.start_base = start_base
        self.destination_base = destination_base
        self.plan: tuple[HanoiMove, ...] = solve(block_count, start_base, destination_base)
        self.on_state = on_state
        self.simulator = getattr(service.controller, "simulator", None)
        self._towers = initial_towers(block_count, start_base)
        self._done = 0
        self._state = "idle"
        self._phase = ""
        self._message = f"ready: {len(self.plan)} moves from base {start_base} to base {destination_base}"
        self._run_allowed = threading.Event()
        self._run_allowed.set()
        self._stop = threading.Event()
        self._finished = threading.Event()
        self._thread: threading.Thread | None = None

    # ------------------------------------------------------------ control
    def start(self) -> None:
        if self._thread is not None:
            return
        self._thread = threading.Thread(target=self._run, name="hanoi-runner", daemon=True)
        self._thread.start()

    def pause(self) -> None:
        """Pause after the current motion (a held block stays held)."""
        if self._state == "running":
            self._run_allowed.clear()

    def resume(self) -> None:
        self._run_allowed.set()

    def stop(self) -> None:
        """Stop now: the current motion is halted, nothing more is sent."""
        self._stop.set()
        self._run_allowed.set()
        if self._state in ("running", "paused"):
            self.service.stop_motion()

    def wait(self, timeout: float | None = None) -> HanoiRunState:
        self._finished.wait(timeout)
        return self.state

    @property
    def state(self) -> HanoiRunState:
        return HanoiRunState(self.block_count, self.start_base, self.destination_base, self._done,
                             len(self.plan), self._state, self._phase, self._message, self._towers)

    # ------------------------------------------------------------ running
    def _set(self, state: str, phase: str, message: str) -> None:
        self._state, self._phase, self._message = state, phase, message
        if self.on_state is not None:
            self.on_state(self.state)

    def _truth(self):
        return self.simulator.ground_truth() if self.simulator is not None else None

    def _sim_towers(self):
        truth = self._truth()
        scene = self.service.config.scene
        return towers_from_blocks(truth.blocks, scene.tower_bases_world_cm, scene.base_tolerance_cm)

    def _actions(self, move: HanoiMove) -> list[tuple[str, Callable[[], Future]]]:
        p, svc = self.positions, self.service
        src, dst = move.from_base - 1, move.to_base - 1
        src_level = len(self._towers[src])
        dst_level = len(self._towers[dst]) + 1
        return [
            ("approach", lambda: svc.move_to(p.clear[src])),
            ("descend", lambda: svc.move_to(p.grip[src][src_level - 1])),
            ("grip", svc.grip),
            ("lift", lambda: svc.move_to(p.clear[src])),
            ("carry", lambda: svc.move_to(p.clear[dst])),
            ("descend to place", lambda: svc.move_to(p.place[dst][dst_level - 1])),
            ("release", svc.ungrip),
            ("lift away", lambda: svc.move_to(p.clear[dst])),
        ]

    def _check_sim(self, move: HanoiMove, phase: str, violations_before: int) -> str | None:
        """On the simulator: what went wrong in this phase, or None."""
        truth = self._truth()
        if truth is None:
            return None
        if phase == "grip":
            held = next((b for b in truth.blocks if b.held), None)
            if held is None:
                return "the grip closed on nothing: no block is held"
            if held.lab_number != move.block:
                return f"the gripper holds {held.block_id}, not block {move.block}"
        if phase == "release" and truth.held_block is not None:
            return f"the gripper opened but still holds {truth.held_block}"
        if len(truth.violations) > violations_before:
            return truth.violations[-1].message
        return None

    def _run(self) -> None:
        try:
            self._run_moves()
        except Exception as exc:  # noqa: BLE001 - the run ends with its reason; the thread must not die silently
            self._set("failed", self._phase, f"failed: {type(exc).__name__}: {exc}")
        finally:
            if self.simulator is not None:
                self.simulator.stop_hanoi()
            self._finished.set()

    def _wait(self, future: Future) -> Exception | None:
        try:
            future.result()
        except Exception as exc:  # noqa: BLE001 - Stopped, MotorStalled, EStopActive, ...: all end the run
            return exc
        return None

    def _run_moves(self) -> None:
        total = len(self.plan)
        if self.simulator is not None:
            towers, astray = self._sim_towers()
            if towers != self._towers or astray:
                where = ", ".join(f"base {i + 1}: {list(t)}" for i, t in enumerate(towers))
                self._set("failed", "start", f"not started: the simulator's tower blocks stand at {where}"
                          f"{f'; {list(astray)} at no base' if astray else ''}; expected blocks "
                          f"{self.block_count}..1 at base {self.start_base}")
                return
            self.simulator.start_hanoi()
        self._set("running", "start", f"starting: {total} moves from base {self.start_base} "
                  f"to base {self.destination_base}")
        error = self._wait(self.service.ungrip())
        if error is not None:
            self._end_with(error, "before move 1 (opening the gripper)")
            return
        for move in self.plan:
            where = f"move {move.number} of {total} (block {move.block} from base {move.from_base} to base {move.to_base})"
            for phase, action in self._actions(move):
                if not self._run_allowed.is_set():
                    self._set("paused", phase, f"paused in {where}, before {phase}")
                    self._run_allowed.wait()
                if self._stop.is_set():
                    self._set("stopped", phase, f"stopped in {where}, before {phase}")
                    return
                self._set("running", phase, f"{where}: {phase}")
                before = len(self._truth().violations) if self.simulator is not None else 0
                error = self._wait(action())
                if error is not None:
                    self._end_with(error, f"{where}, {phase}")
                    return
                problem = self._check_sim(move, phase, before)
                if problem is not None:
                    self._set("failed", phase, f"{where} failed at {phase}: {problem}")
                    return
            self._towers = apply_move(self._towers, move)
            self._done = move.number
        self._set("running", "soft home", f"all {total} moves made: soft home")
        error = self._wait(self.service.soft_home())
        if error is not None:
            self._end_with(error, "soft home at the end")
            return
        if self.simulator is not None:
            towers, astray = self._sim_towers()
            if not is_complete(towers, self.block_count, self.destination_base) or astray:
                self._set("failed", "", f"after {total} moves the simulator's towers are {[list(t) for t in towers]}, "
                          f"not the whole tower at base {self.destination_base}")
                return
        self._set("done", "", f"done: {total} moves, the tower stands at base {self.destination_base}")

    def _end_with(self, error: Exception, where: str) -> None:
        if self.service.estopped:
            self._set("stopped", self._phase, f"stopped by the e-stop in {where}")
        elif self._stop.is_set():
            self._set("stopped", self._phase, f"stopped in {where}")
        else:
            self._set("failed", self._phase, f"{where} failed: {error}")
