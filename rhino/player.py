"""`ProgramPlayer`: plays a teach-pendant program through the `RobotService`.

Play, pause, resume, stop and single-step (run the next step, then pause).
Progress goes to a callback as `PlayerState` (step index, of how many, state),
on the player's thread.

>>> from rhino.config import load_default_config
>>> from rhino.controller import open_controller
>>> from rhino.program import Program, Step
>>> from rhino.service import RobotService
>>> cfg = load_default_config()
>>> svc = RobotService(open_controller("rhinosim://?clock=fast", "mark4", cfg), cfg, poll_s=0.01)
>>> svc.start()
>>> prog = Program("two", (Step.move({"F": 40}), Step.move({"E": -30})))
>>> player = ProgramPlayer(svc, prog); player.play(); player.wait(timeout=10).state
'done'
>>> svc.snapshot().status.counts["F"], svc.snapshot().status.counts["E"]
(40, -30)
>>> svc.close()
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass

from rhino.program import Program, Step
from rhino.service import RobotService

STATES = ("idle", "running", "paused", "stopped", "done", "failed")


@dataclass(frozen=True)
class PlayerState:
    """Where a run is: `index` is the step running (or next to run), 0-based."""

    program_name: str
    index: int
    total: int
    state: str
    message: str = ""

    @property
    def fraction(self) -> float:
        return 1.0 if self.total == 0 else min(1.0, self.index / self.total)


class ProgramPlayer:
    def __init__(
        self,
        service: RobotService,
        program: Program,
        on_state: Callable[[PlayerState], None] | None = None,
    ) -> None:
        self.service = service
        self.program = program
        self.on_state = on_state
        self._index = 0
        self._state = "idle"
        self._message = ""
        self._run_allowed = threading.Event()
        self._single_step = False
        self._stop = threading.Event()
        self._finished = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()

    # ------------------------------------------------------------ control
    def play(self) -> None:
        """Start from the first step, or resume a paused run."""
        with self._lock:
            self._single_step = False
            if self._thread is None or not self._thread.is_alive():
                self._start()
            self._run_allowed.set()

    def step(self) -> None:
        """Run the next step, then pause."""
        with self._lock:
            self._single_step = True
            if self._thread is None or not self._thread.is_alive():
                self._start()
            self._run_allowed.set()

    def pause(self) -> None:
        """Pause before the next step (the current one finishes)."""
        self._run_allowed.clear()
        if self._state == "running":
            self._set("paused", "paused: resume with play, or step")

    def resume(self) -> None:
        self.play()

    def stop(self) -> None:
        """Stop now: the current motion is halted, the rest is not run."""
        self._stop.set()
        self._run_allowed.set()
        self.service.stop_motion()

    def wait(self, timeout: float | None = None) -> PlayerState:
        self._finished.wait(timeout)
        return self.state

    @property
    def state(self) -> PlayerState:
        return PlayerState(self.program.name, self._index, len(self.program.steps), self._state, self._message)

    # ------------------------------------------------------------ running
    def _start(self) -> None:
        self._index = 0
        self._stop.clear()
        self._finished.clear()
        self._thread = threading.Thread(target=self._run, name="program-player", daemon=True)
        self._thread.start()

    def _set(self, state: str, message: str = "") -> None:
        self._state = state
        self._message = message
        if self.on_state is not None:
            self.on_state(self.state)

    def _submit(self, step: Step) -> Future:
        if step.kind == "move":
            return self.service.move_to(step.counts_map)
        if step.kind == "grip":
            return self.service.grip()
        if step.kind == "ungrip":
            return self.service.ungrip()
        return self.service.soft_home()

    def _run(self) -> None:
        steps = self.program.steps
        try:
            while self._index < len(steps):
                if not self._run_allowed.is_set():
                    self._set("paused", f"paused before step {self._index + 1}")
                self._run_allowed.wait()
                if self._stop.is_set():
                    self._set("stopped", f"stopped before step {self._index + 1}")
                    return
                step = steps[self._index]
                self._set("running", f"step {self._index + 1} of {len(steps)}: {step.describe()}")
                try:
                    self._submit(step).result()
                except Exception as exc:  # noqa: BLE001 - any failure ends the run, with its reason
                    if self._stop.is_set():
                        self._set("stopped", f"stopped during step {self._index + 1}")
                    else:
                        self._set("failed", f"step {self._index + 1} ({step.describe()}) failed: {exc}")
                    return
                self._index += 1
                if self._stop.is_set():
                    self._set("stopped", f"stopped after step {self._index}")
                    return
                if self._single_step:
                    self._run_allowed.clear()
                    if self._index < len(steps):
                        self._set("paused", f"stepped: next is step {self._index + 1}")
            self._set("done", f"done: all {len(steps)} steps played")
        finally:
            self._finished.set()
