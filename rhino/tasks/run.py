"""One run engine for whatever the arm does step by step: programs, Hanoi, pick and place.

A `RunPlan` says what to do: units (a program's steps, Hanoi's moves), each
a few `Action`s (a motion, a grip) submitted to the robot service, with
optional checks between them. A `Runner` carries a plan out on its own
thread: play, pause (after the current motion), resume, single-step (one
unit, then pause), stop (halts the motion now; nothing more is sent).
Progress goes to a callback as `RunProgress`, on the runner's thread (or
the caller's, for pause). The e-stop or a failed action ends the run with
the reason, naming the unit and the action.

>>> from concurrent.futures import Future
>>> def done() -> Future:
...     f = Future(); f.set_result(None); return f
>>> plan = SimplePlan("demo", [Unit("unit 1", lambda: [Action("wave", done)])])
>>> runner = Runner(None, plan); runner.play(); runner.wait(timeout=5).state
<RunState.DONE: 'done'>
>>> runner.progress.program_run()
ProgramRun(program='demo', event='end', step_index=1, step_count=1, detail='done: 1 units')
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Protocol

from rhino.topics.messages import ProgramRun


class RunState(StrEnum):
    """Where a run is. A StrEnum, so it reads and records as its plain name."""

    IDLE = "idle"
    RUNNING = "running"
    PAUSED = "paused"
    STOPPED = "stopped"
    DONE = "done"
    FAILED = "failed"

    @property
    def finished(self) -> bool:
        return self in (RunState.STOPPED, RunState.DONE, RunState.FAILED)


# The `/rhino/program` event each state is recorded as.
_EVENTS = {
    RunState.IDLE: "idle", RunState.RUNNING: "step", RunState.PAUSED: "pause",
    RunState.STOPPED: "abort", RunState.DONE: "end", RunState.FAILED: "error",
}


@dataclass(frozen=True)
class RunProgress:
    """A run's state: `index` units are finished; the one running is `index + 1`."""

    name: str
    state: RunState
    index: int
    total: int
    message: str = ""
    phase: str = ""  # "start" when the run starts, then the action running ("" between units)

    @property
    def fraction(self) -> float:
        return 1.0 if self.total == 0 else min(1.0, self.index / self.total)

    @property
    def finished(self) -> bool:
        return self.state.finished

    def program_run(self) -> ProgramRun:
        """The `/rhino/program` message for this state (what the recording keeps)."""
        start = self.state is RunState.RUNNING and self.phase == "start"
        return ProgramRun(self.name, "start" if start else _EVENTS[self.state], self.index, self.total,
                          self.message)


@dataclass(frozen=True)
class Action:
    """One thing the arm does: `submit()` hands it to the robot service.

    `where` names it in messages when it belongs to no unit (the run's
    opening and closing actions).
    """

    phase: str
    submit: Callable[[], Future]
    where: str = ""


@dataclass(frozen=True)
class Unit:
    """A step of progress: its actions are made when it starts (they may depend on earlier units)."""

    label: str
    actions: Callable[[], Sequence[Action]]


class RunPlan(Protocol):
    """What a run does; `Runner` does the when. Checks return a problem, or None."""

    name: str
    units: Sequence[Unit]

    def check_start(self) -> str | None: ...
    def start_message(self) -> str: ...
    def opening(self) -> Sequence[Action]: ...
    def check(self, unit: int, phase: str) -> str | None: ...
    def unit_done(self, unit: int) -> None: ...
    def closing(self) -> Sequence[Action]: ...
    def check_end(self) -> str | None: ...
    def done_message(self) -> str: ...
    def close(self) -> None: ...


@dataclass
class SimplePlan:
    """A plan of units and nothing else: no checks, no opening or closing actions."""

    name: str
    units: Sequence[Unit]
    closing_actions: Sequence[Action] = field(default_factory=tuple)

    def check_start(self) -> str | None:
        return None

    def start_message(self) -> str:
        return f"starting: {len(self.units)} units"

    def opening(self) -> Sequence[Action]:
        return ()

    def check(self, unit: int, phase: str) -> str | None:
        return None

    def unit_done(self, unit: int) -> None:
        pass

    def closing(self) -> Sequence[Action]:
        return self.closing_actions

    def check_end(self) -> str | None:
        return None

    def done_message(self) -> str:
        return f"done: {len(self.units)} units"

    def close(self) -> None:
        pass


class Runner:
    """Carries out a `RunPlan` on the robot service, once, on its own thread."""

    def __init__(
        self,
        service,  # rhino.tasks.service.RobotService, or anything with estopped and stop_motion()
        plan: RunPlan,
        on_progress: Callable[[RunProgress], None] | None = None,
        ready_message: str = "",
    ) -> None:
        self.service = service
        self.plan = plan
        self.on_progress = on_progress
        self._progress = RunProgress(plan.name, RunState.IDLE, 0, len(plan.units), ready_message)
        self._run_allowed = threading.Event()
        self._single_step = False
        self._stop = threading.Event()
        self._finished = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()

    # ------------------------------------------------------------ control
    def play(self) -> None:
        """Start the run, or resume a paused one."""
        self._go(single_step=False)

    start = play

    def resume(self) -> None:
        self.play()

    def step(self) -> None:
        """Run the next unit, then pause."""
        self._go(single_step=True)

    def pause(self) -> None:
        """Pause before the next action (the current motion finishes; a held block stays held)."""
        if not self._progress.finished:
            self._run_allowed.clear()

    def stop(self) -> None:
        """Stop now: the current motion is halted, nothing more is sent."""
        self._stop.set()
        self._run_allowed.set()
        if self._progress.state in (RunState.RUNNING, RunState.PAUSED) and self.service is not None:
            self.service.stop_motion()

    def wait(self, timeout: float | None = None) -> RunProgress:
        self._finished.wait(timeout)
        return self.progress

    @property
    def progress(self) -> RunProgress:
        return self._progress

    @property
    def started(self) -> bool:
        return self._thread is not None

    @property
    def pause_pending(self) -> bool:
        """A pause was asked for and the run has not reached it yet (the motion still runs)."""
        return (not self._run_allowed.is_set() and self._thread is not None
                and self._progress.state is RunState.RUNNING)

    @property
    def stop_pending(self) -> bool:
        """A stop was asked for and the run has not ended yet."""
        return self._stop.is_set() and not self._progress.finished

    # ------------------------------------------------------------ running
    def _go(self, single_step: bool) -> None:
        with self._lock:
            self._single_step = single_step
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name=f"run-{self.plan.name}", daemon=True)
                self._thread.start()
            self._run_allowed.set()

    def _set(self, state: RunState, phase: str, message: str) -> None:
        self._progress = replace(self._progress, state=state, phase=phase, message=message)
        if self.on_progress is not None:
            self.on_progress(self._progress)

    def _run(self) -> None:
        try:
            self._run_plan()
        except Exception as exc:  # noqa: BLE001 - the run ends with its reason; the thread must not die silently
            self._set(RunState.FAILED, self._progress.phase, f"failed: {type(exc).__name__}: {exc}")
        finally:
            self.plan.close()
            self._finished.set()

    def _run_plan(self) -> None:
        plan = self.plan
        problem = plan.check_start()
        if problem is not None:
            self._set(RunState.FAILED, "start", f"not started: {problem}")
            return
        self._run_allowed.wait()
        self._set(RunState.RUNNING, "start", plan.start_message())
        # The opening actions (opening the gripper) report as part of the start.
        if not all(self._do(action, action.where, -1, report=False) for action in plan.opening()):
            return
        for i, unit in enumerate(plan.units):
            for action in unit.actions():
                if not self._gate(unit.label, action.phase) or not self._do(action, unit.label, i):
                    return
            plan.unit_done(i)
            self._progress = replace(self._progress, index=i + 1)
            if self._stop.is_set():
                self._set(RunState.STOPPED, "", f"stopped after {unit.label}")
                return
            if self._single_step and i + 1 < len(plan.units):
                self._run_allowed.clear()
                self._set(RunState.PAUSED, "", f"stepped: next is {plan.units[i + 1].label}")
        for action in plan.closing():
            if not self._gate(action.where, action.phase) or not self._do(action, action.where, -1):
                return
        problem = plan.check_end()
        if problem is not None:
            self._set(RunState.FAILED, "", problem)
            return
        self._set(RunState.DONE, "", plan.done_message())

    def _gate(self, label: str, phase: str) -> bool:
        """Wait here while paused; False if the run was stopped."""
        point = f"in {label}, before {phase}" if phase else f"before {label}"
        if not self._run_allowed.is_set():
            if self._progress.state is not RunState.PAUSED:
                self._set(RunState.PAUSED, phase, f"paused {point}")
            self._run_allowed.wait()
        if self._stop.is_set():
            self._set(RunState.STOPPED, phase, f"stopped {point}")
            return False
        return True

    def _do(self, action: Action, label: str, unit: int, report: bool = True) -> bool:
        """Run one action to its end; False (with the reason set) if the run must end.

        `unit` is the unit's index, or -1 for the run's opening and closing actions.
        """
        if report:
            self._set(RunState.RUNNING, action.phase,
                      f"{label}: {action.phase}" if action.phase and unit >= 0 else label)
        try:
            action.submit().result()
        except Exception as exc:  # noqa: BLE001 - Stopped, MotorStalled, EStopActive, ...: all end the run
            where = f"{label}, {action.phase}" if action.phase and unit >= 0 else label
            if self.service is not None and self.service.estopped:
                self._set(RunState.STOPPED, action.phase, f"stopped by the e-stop in {where}")
            elif self._stop.is_set():
                self._set(RunState.STOPPED, action.phase, f"stopped in {where}")
            else:
                self._set(RunState.FAILED, action.phase, f"{where} failed: {exc}")
            return False
        if unit >= 0:
            problem = self.plan.check(unit, action.phase)
            if problem is not None:
                self._set(RunState.FAILED, action.phase, f"{label} failed at {action.phase}: {problem}")
                return False
        return True


__all__ = ["Action", "RunPlan", "RunProgress", "RunState", "Runner", "SimplePlan", "Unit"]
