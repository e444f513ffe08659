"""`RobotService`: one thread that owns the controller for the app.

Actions (jog, move, grip, home) queue up and run one at a time; between them
the thread polls the controller's status. Every status and every outcome goes
to the listeners (the app turns them into messages; the recorder gets them
from the bus). `estop()` works from any thread at once: it empties the queue,
halts every motor and refuses further actions until `clear_estop()`.

>>> from rhino.config import load_default_config
>>> from rhino.controller import open_controller
>>> cfg = load_default_config()
>>> svc = RobotService(open_controller("rhinosim://?clock=fast", "mark4", cfg), cfg, poll_s=0.01)
>>> svc.start(); svc.jog("F", 10).result(timeout=5); svc.snapshot().status.counts["F"]
10
>>> svc.close()
"""

from __future__ import annotations

import operator
import queue
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from rhino.config import MOTOR_LETTERS, RobotConfig
from rhino.controller import Controller, ControllerStatus, LimitRefused
from rhino.errors import RhinoError
from rhino.model.encoders import angles_to_counts
from rhino.tasks.snapshots import ActionEvent, RobotSnapshot, SnapshotPublisher

if TYPE_CHECKING:
    from rhino.sim.truth import GroundTruth


class EStopActive(RhinoError):
    """An action was asked for while the e-stop is on."""


@dataclass
class _Action:
    name: str
    run: Callable[[Controller], None]
    future: Future = field(default_factory=Future)
    targets: dict[str, int] | None = None
    jog: tuple[str, int] | None = None


class RobotService:
    def __init__(
        self,
        controller: Controller,
        config: RobotConfig,
        poll_s: float = 0.1,
        clock_ns: Callable[[], int] = time.monotonic_ns,
    ) -> None:
        self.controller = controller
        self.config = config
        self.publisher = SnapshotPublisher(config)
        self.arm = self.publisher.arm
        self.poll_s = poll_s
        self.clock_ns = clock_ns
        self._queue: queue.Queue[_Action | None] = queue.Queue()
        self._pending_jogs: dict[str, _Action] = {}
        self._pending_lock = threading.Lock()
        self._estop = threading.Event()
        self._thread: threading.Thread | None = None
        self._closing = threading.Event()
        self._busy: str | None = None
        self._targets: dict[str, int] = {}
        self._poll_error: str | None = None

    # ------------------------------------------------------------ listeners
    def add_listener(self, callback: Callable[[object], None]) -> None:
        """`callback(event)` gets RobotSnapshot (when the state changed) and ActionEvent
        objects, on the service thread. One that raises is logged; the robot thread goes on."""
        self.publisher.add_listener(callback)

    def _emit(self, event: object) -> None:
        self.publisher.emit(event)

    @property
    def _snapshot(self) -> RobotSnapshot | None:
        return self.publisher.latest

    # ------------------------------------------------------------ lifecycle
    def start(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="robot-service", daemon=True)
            self._thread.start()

    def close(self) -> None:
        self._closing.set()
        self._queue.put(None)
        if self._thread is not None:
            self._thread.join(timeout=5)
        self.controller.close()

    # ------------------------------------------------------------ e-stop
    @property
    def estopped(self) -> bool:
        return self._estop.is_set()

    def estop(self) -> None:
        """Halt every motor now and refuse actions until cleared. Any thread."""
        self._estop.set()
        self._drain(EStopActive("cancelled by the e-stop"))
        try:
            self.controller.stop()
        except RhinoError as exc:
            self._emit(ActionEvent("e-stop", "failed", str(exc), type(exc).__name__))
        self._emit(ActionEvent("e-stop", "done"))
        self._publish_snapshot(poll=False)

    def clear_estop(self) -> None:
        self._estop.clear()
        self._emit(ActionEvent("e-stop cleared", "done"))
        self._publish_snapshot(poll=False)

    def _drain(self, exc: Exception) -> None:
        with self._pending_lock:
            self._pending_jogs.clear()
        while True:
            try:
                action = self._queue.get_nowait()
            except queue.Empty:
                return
            if action is not None and not action.future.done():
                action.future.set_exception(exc)

    # ------------------------------------------------------------ actions
    def submit(
        self, name: str, run: Callable[[Controller], None], targets: Mapping[str, int] | None = None
    ) -> Future:
        """Queue an action; its Future fails with the controller's error, or EStopActive."""
        action = _Action(name, run, targets=dict(targets) if targets else None)
        if self._estop.is_set():
            return self._refused(action, f"{name} refused: the e-stop is on (clear it first)")
        self._queue.put(action)
        return action.future

    def _refused(self, action: _Action, message: str) -> Future:
        error = EStopActive(message)
        self._emit(ActionEvent(action.name, "failed", message, "EStopActive"))
        action.future.set_exception(error)
        return action.future

    def jog(self, motor: str, counts: int) -> Future:
        """Jog one motor; jogs of a motor not yet started merge into one motion (their sum).

        The merge is not bounded here: the app sends one jog at a time and bounds what a held
        key leaves to do (app/lab/robot_link.py, app/lab/jog_presses.py)."""
        if motor not in MOTOR_LETTERS:
            future: Future = Future()
            future.set_exception(RhinoError(f'unknown motor "{motor}": expected one of A..F'))
            return future
        with self._pending_lock:
            pending = self._pending_jogs.get(motor)
            if pending is not None and pending.jog is not None:
                total = pending.jog[1] + counts
                pending.jog = (motor, total)
                pending.name = f"jog {motor} {total:+d}"
                return pending.future
            action = _Action(f"jog {motor} {counts:+d}", lambda c: None, jog=(motor, counts))
            if self._estop.is_set():
                return self._refused(action, f"jog {motor} refused: the e-stop is on (clear it first)")
            self._pending_jogs[motor] = action
        self._queue.put(action)
        return action.future

    def move_to(self, targets: Mapping[str, int]) -> Future:
        t = dict(targets)
        text = " ".join(f"{m}={n}" for m, n in t.items())
        return self.submit(f"move {text}", lambda c: c.move_to(t), targets=t)

    def move_to_angles(self, angles_deg: Sequence[float]) -> Future:
        counts = angles_to_counts(self.config, angles_deg)
        return self.move_to(counts)

    def grip(self) -> Future:
        g = self.config.gripper
        return self.submit("close gripper", lambda c: c.grip(), targets={g.motor: g.closed_counts})

    def ungrip(self) -> Future:
        g = self.config.gripper
        return self.submit("open gripper", lambda c: c.ungrip(), targets={g.motor: g.open_counts})

    def hard_home(self) -> Future:
        return self.submit("hard home", lambda c: c.hard_home(), targets={m: 0 for m in MOTOR_LETTERS})

    def soft_home(self) -> Future:
        return self.submit("soft home", lambda c: c.soft_home(), targets={m: 0 for m in MOTOR_LETTERS})

    def reconnect(self) -> Future:
        """Open the controller's port again (after a lost device) and greet it."""
        return self.submit("reconnect", lambda c: c.reconnect())

    def stop_motion(self) -> None:
        """Halt the current motion (not an e-stop: later actions still run)."""
        self._drain(RhinoError("cancelled by stop"))
        try:
            self.controller.stop()
        except RhinoError as exc:
            self._emit(ActionEvent("stop", "failed", str(exc), type(exc).__name__))

    # ------------------------------------------------------------ state
    def snapshot(self) -> RobotSnapshot:
        if self._snapshot is None:
            self._publish_snapshot(poll=True)
        assert self._snapshot is not None
        return self._snapshot

    def _truth(self) -> GroundTruth | None:
        sim = self.controller.simulator
        return sim.ground_truth() if sim is not None else None

    def _publish_snapshot(self, poll: bool, status: ControllerStatus | None = None) -> None:
        if status is None and (poll or self._snapshot is None):
            try:
                status = self.controller.status()
            except RhinoError as exc:
                # Polls repeat: report a failure when it starts or changes, not every poll.
                if str(exc) != self._poll_error:
                    self._poll_error = str(exc)
                    self._emit(ActionEvent("status", "failed", str(exc), type(exc).__name__))
            else:
                if self._poll_error is not None:
                    self._poll_error = None
                    self._emit(ActionEvent("status", "done"))
        if status is None:
            if self._snapshot is None:
                status = ControllerStatus(counts={m: 0 for m in MOTOR_LETTERS}, error="no status yet")
            else:
                status = self._snapshot.status
        self.publisher.publish(
            self.clock_ns(), status, estopped=self._estop.is_set(), targets=self._targets,
            busy=self._busy, truth=self._truth(),
        )

    def _run(self) -> None:
        self._publish_snapshot(poll=True)
        while not self._closing.is_set():
            try:
                action = self._queue.get(timeout=self.poll_s)
            except queue.Empty:
                self._publish_snapshot(poll=True)
                continue
            if action is None:
                break
            if action.jog is not None:
                with self._pending_lock:
                    if self._pending_jogs.get(action.jog[0]) is action:
                        del self._pending_jogs[action.jog[0]]
                motor, counts = action.jog
                action.run = operator.methodcaller("jog", motor, counts)
                base = self._snapshot.status.counts[motor] if self._snapshot else 0
                action.targets = {motor: base + counts}
            self._execute(action)

    def _execute(self, action: _Action) -> None:
        if action.future.done():
            return
        if self._estop.is_set():
            action.future.set_exception(EStopActive(f"{action.name} refused: the e-stop is on"))
            return
        targets_before = dict(self._targets)
        if action.targets:
            self._targets.update(action.targets)
        self._busy = action.name
        self._emit(ActionEvent(action.name, "started"))
        self._publish_snapshot(poll=False)
        watching = threading.Event()
        watcher = threading.Thread(target=self._watch, args=(watching,), name="robot-watch", daemon=True)
        watcher.start()
        outcome: Exception | None = None
        try:
            action.run(self.controller)
        except Exception as exc:  # noqa: BLE001 - report anything; the thread must live on
            outcome = exc
        watching.set()
        watcher.join()
        self._busy = None
        if isinstance(outcome, LimitRefused):
            self._targets = targets_before  # nothing was sent: the old targets stand
        # The snapshot first, so a caller woken by the future sees the new state.
        self._publish_snapshot(poll=True)
        if outcome is None:
            self._emit(ActionEvent(action.name, "done"))
            action.future.set_result(None)
        else:
            text = str(outcome) if isinstance(outcome, RhinoError) else f"{type(outcome).__name__}: {outcome}"
            self._emit(ActionEvent(action.name, "failed", text, type(outcome).__name__))
            action.future.set_exception(outcome)

    def _watch(self, done: threading.Event) -> None:
        """While an action blocks the controller, keep the views moving.

        `controller.snapshot()` is the last-seen status, kept current by the
        driver during a move without using the line; the simulator's truth is
        always fresh.
        """
        while not done.wait(self.poll_s):
            self._publish_snapshot(poll=False, status=self.controller.snapshot())
