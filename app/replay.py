"""Replaying a recorded session in the app.

`ReplayService` stands where the `RobotService` stands in a live session: the
app's views get the same `RobotSnapshot`s, rebuilt from what the replay clock
publishes on the bus (`/rhino/encoders`, `/sim/world`), so a view cannot tell
replay from live. Robot actions are refused: nothing is sent to a robot.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path

from app.replay_feeds import ReplayIndex, ReplayState
from recordings.reader import Recording
from recordings.replay import MAX_RATE, MIN_RATE, ReplayClock
from rhino.config import MOTOR_LETTERS, RobotConfig
from rhino.controller import ControllerStatus
from rhino.errors import RhinoError
from rhino.tasks.snapshots import ActionEvent, Listener, RobotSnapshot, SnapshotPublisher
from rhino.topics.bus import ENCODERS, SIM_WORLD, Bus, Envelope
from rhino.topics.messages import EncoderState, SimWorld

RATES = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0)


class ReplayOnly(RhinoError):
    """A robot action asked for while replaying a recording."""


@dataclass(frozen=True)
class ReplayBlock:
    """A recorded block, with the attributes the views read off the simulator's."""

    block_id: str
    position_world_cm: tuple[float, float, float]
    colour: str
    size_cm: float
    held: bool
    lab_number: int | None
    is_tower_block: bool


@dataclass(frozen=True)
class ReplayTruth:
    """The recorded `/sim/world`, shaped like the simulator's ground truth."""

    true_angles_deg: tuple[float, ...]
    tool_position_world_cm: tuple[float, float, float]
    blocks: tuple[ReplayBlock, ...]
    held_block: str | None
    collisions: tuple[str, ...]
    violations: tuple[str, ...]

    @staticmethod
    def from_message(world: SimWorld) -> ReplayTruth:
        def number(block_id: str) -> int | None:
            digits = "".join(ch for ch in block_id if ch.isdigit())
            return int(digits) if block_id.startswith("tower") and digits else None

        blocks = tuple(
            ReplayBlock(b.block_id, b.position_cm, b.colour, b.size_cm, b.held, number(b.block_id),
                        b.block_id.startswith("tower"))
            for b in world.blocks
        )
        return ReplayTruth(world.true_angles_deg, world.tool_position_cm, blocks,
                           world.held_block or None, world.collisions, world.violations)


def status_from_message(state: EncoderState) -> ControllerStatus:
    return ControllerStatus(
        counts={m.letter: m.counts for m in state.motors},
        moving=tuple(m.letter for m in state.motors if m.moving),
        stalled=tuple(m.letter for m in state.motors if m.stalled),
        limit_switches={m.letter: m.limit_switch_closed for m in state.motors},
        error=state.error or None,
    )


def targets_from_message(state: EncoderState) -> dict[str, int] | None:
    """Where the host had sent each motor (None: a recording made before targets were recorded)."""
    targets = {m.letter: m.target_counts for m in state.motors if m.target_counts is not None}
    return targets or None


class ReplayService:
    """The robot service's surface, fed by a recording instead of a controller."""

    def __init__(self, path: str | Path, config: RobotConfig, bus: Bus) -> None:
        self.path = Path(path)
        self.config = config
        self.publisher = SnapshotPublisher(config)
        self.arm = self.publisher.arm
        self.bus = bus
        self.recording = Recording.open(self.path)  # RecordingError on a bad file
        self.clock = ReplayClock(self.recording, bus)
        self._status: ControllerStatus | None = None
        self._targets: dict[str, int] | None = None
        self._estopped = False
        self._busy: str | None = None
        self._truth: ReplayTruth | None = None
        self._subscriptions = [bus.subscribe(ENCODERS, self._on_encoders), bus.subscribe(SIM_WORLD, self._on_world)]
        self._window_ns: tuple[int, int] | None = None
        # The panes' state at any time, for a seek (its own reader: the clock's thread reads this one).
        self.index = ReplayIndex(self.path)
        self._rebuild_listeners: list[Callable[[ReplayState], None]] = []
        self.last_step: Envelope | None = None

    # ------------------------------------------------------------ bus -> snapshots
    def _on_encoders(self, envelope: Envelope) -> None:
        self._take_encoders(envelope.message)
        self._emit_snapshot(envelope.log_time_ns)

    def _take_encoders(self, state: EncoderState | None) -> None:
        self._status = status_from_message(state) if state else None
        self._targets = targets_from_message(state) if state else None
        # The host's e-stop and busy text as recorded (older recordings: off, idle).
        self._estopped = bool(state and state.estopped)
        self._busy = (state.busy or None) if state else None

    def _on_world(self, envelope: Envelope) -> None:
        self._truth = ReplayTruth.from_message(envelope.message)
        self._emit_snapshot(envelope.log_time_ns)

    def _emit_snapshot(self, log_time_ns: int) -> None:
        status = self._status or ControllerStatus(counts={m: 0 for m in MOTOR_LETTERS}, error="no encoder state yet")
        self.publisher.publish(log_time_ns, status, estopped=self._estopped, targets=self._targets,
                               truth=self._truth, busy=self._busy)

    # ------------------------------------------------------------ the service surface
    def add_listener(self, callback: Listener) -> None:
        self.publisher.add_listener(callback)

    def start(self) -> None:
        self.clock.start()
        self.clock.play()

    def close(self) -> None:
        self.clock.close()
        for sub in self._subscriptions:
            sub.close()
        self.recording.close()
        self.index.close()

    def add_rebuild_listener(self, callback: Callable[[ReplayState], None]) -> None:
        """Called with the state at the new playhead after every seek, before any message from there."""
        self._rebuild_listeners.append(callback)

    def snapshot(self) -> RobotSnapshot | None:
        return self.publisher.latest

    @property
    def estopped(self) -> bool:
        """A replay has no e-stop of its own: its e-stop key pauses the replay (the
        recorded e-stop shows in the snapshots, as it did live)."""
        return False

    def refuse(self, what: str) -> Future:
        """A robot action refused: the notice says a replay sends nothing (the future holds the error)."""
        future: Future = Future()
        error = ReplayOnly(f"replaying {self.path.name}; nothing is sent to a robot")
        self.publisher.emit(ActionEvent(what, "failed", str(error), "ReplayOnly"))
        future.set_exception(error)
        return future

    def jog(self, motor: str, counts: int) -> Future:
        return self.refuse(f"jog {motor} {counts:+d}")

    def move_to(self, targets: Mapping[str, int]) -> Future:
        return self.refuse("move")

    def move_to_angles(self, angles_deg: Sequence[float]) -> Future:
        return self.refuse("move")

    def grip(self) -> Future:
        return self.refuse("close gripper")

    def ungrip(self) -> Future:
        return self.refuse("open gripper")

    def hard_home(self) -> Future:
        return self.refuse("hard home")

    def soft_home(self) -> Future:
        return self.refuse("soft home")

    def reconnect(self) -> Future:
        return self.refuse("reconnect")

    def estop(self) -> None:
        """In replay the e-stop pauses the replay: nothing moves anyway."""
        self.clock.pause()

    def clear_estop(self) -> None:
        pass

    def stop_motion(self) -> None:
        self.clock.pause()

    # ------------------------------------------------------------ replay controls
    def toggle_play(self) -> None:
        if self.clock.playing:
            self.clock.pause()
        else:
            self.clock.play()

    def change_rate(self, direction: int) -> float:
        current = self.clock.rate
        index = min(range(len(RATES)), key=lambda i: abs(RATES[i] - current))
        rate = RATES[max(0, min(len(RATES) - 1, index + direction))]
        self.clock.set_rate(min(MAX_RATE, max(MIN_RATE, rate)))
        return rate

    def seek_by(self, seconds: float) -> None:
        self.seek_to(self.clock.position_ns + int(seconds * 1e9))

    def seek_to(self, log_time_ns: int) -> None:
        """Go to `log_time_ns` (clamped), playing or paused: the robot's snapshot and the
        rebuild listeners get the state there before any message from there is published."""
        with self.clock.quiet():
            self.clock.seek(log_time_ns)
            state = self.index.state_at(self.clock.position_ns)
            self._take_encoders(state.encoders)
            self._truth = ReplayTruth.from_message(state.world) if state.world else None
            self._emit_snapshot(self.clock.position_ns)
            for callback in self._rebuild_listeners:
                callback(state)

    def step(self) -> Envelope | None:
        """Pause and publish the next message (kept as `last_step`, for the header)."""
        self.clock.pause()
        self.last_step = self.clock.step()
        return self.last_step

    def window_ns(self) -> tuple[int, int]:
        """The part of the recording the timeline shows (log time, ns): all of it unless set."""
        return self._window_ns or (self.clock.start_ns, self.clock.end_ns)

    def set_window_ns(self, start_ns: int, end_ns: int) -> None:
        """Show `start_ns`..`end_ns` (clamped to the recording; an empty window is the whole)."""
        start_ns, end_ns = max(start_ns, self.clock.start_ns), min(end_ns, self.clock.end_ns)
        self._window_ns = (start_ns, end_ns) if start_ns < end_ns else None

    def position_text(self) -> str:
        c = self.clock
        done_s = (c.position_ns - c.start_ns) / 1e9
        total_s = (c.end_ns - c.start_ns) / 1e9
        state = "playing" if c.playing else ("at the end" if c.finished else "paused")
        # Paused, to the millisecond: a step moves the playhead by a few ms at most.
        done = f"{done_s:6.1f}" if c.playing else f"{done_s:8.3f}"
        # The clock and the state first, the file's name last: a narrow header cuts the name.
        text = f"replay {done} / {total_s:.1f} s  {c.rate:g}x  {state}"
        if not c.playing and self.last_step is not None and self.last_step.log_time_ns == c.position_ns:
            text += f"  (stepped: {self.last_step.topic})"
        return f"{text}  {self.path.name}"
