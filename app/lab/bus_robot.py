"""A robot seen only through the bus: the snapshots rebuilt from its topics, every action refused.

`BusRobot` stands where the `RobotService` stands in a live session, for the
two read-only views: a replay (`app/lab/replay.py`, the bus fed by the replay
clock) and a station watched from the classroom (`app/lab/remote.py`, the bus fed
from the network). The views get the same `RobotSnapshot`s, rebuilt from
`/rhino/encoders` and `/sim/world`, so a view cannot tell them from live.
Nothing is ever sent to a robot: each action is refused with the subclass's
`refusal()` text, as an `ActionEvent` ("failed") the screen notifies.

>>> from rhino.config import load_default_config
>>> from rhino.topics.bus import Bus
>>> class Shown(BusRobot):
...     def refusal(self):
...         return ReadOnlyError("only shown")
>>> robot = Shown(load_default_config(), Bus())
>>> robot.jog("F", 10).exception()
ReadOnlyError('only shown')
>>> robot.close()
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from concurrent.futures import Future
from dataclasses import dataclass

from rhino.config import MOTOR_LETTERS, RobotConfig
from rhino.controller import ControllerStatus
from rhino.errors import RhinoError
from rhino.sim.world import BlockState
from rhino.tasks.snapshots import ActionEvent, Listener, RobotSnapshot, SnapshotPublisher
from rhino.topics.bus import ENCODERS, SIM_WORLD, Bus, Envelope
from rhino.topics.messages import EncoderState, SimWorld


class ReadOnlyError(RhinoError):
    """A robot action asked for in a read-only view (its subclass names which)."""


@dataclass(frozen=True)
class ReplayBlock(BlockState):
    """A published block: the simulator's `BlockState` (what the views read) and whether it is held."""

    held: bool = False


@dataclass(frozen=True)
class ReplayTruth:
    """A `/sim/world` message, shaped like the simulator's ground truth."""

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
            ReplayBlock(block_id=b.block_id, position_world_cm=b.position_cm, colour=b.colour,
                        is_tower_block=b.block_id.startswith("tower"), lab_number=number(b.block_id),
                        size_cm=b.size_cm, held=b.held)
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


class BusRobot:
    """The robot service's surface over the bus; subclasses say why nothing is sent (`refusal`)."""

    def __init__(self, config: RobotConfig, bus: Bus) -> None:
        self.config = config
        self.publisher = SnapshotPublisher(config)
        self.arm = self.publisher.arm
        self.bus = bus
        self._status: ControllerStatus | None = None
        self._targets: dict[str, int] | None = None
        self._estopped = False
        self._busy: str | None = None
        self._truth: ReplayTruth | None = None
        self._subscriptions = [bus.subscribe(ENCODERS, self._on_encoders), bus.subscribe(SIM_WORLD, self._on_world)]

    # ------------------------------------------------------------ bus -> snapshots
    def _on_encoders(self, envelope: Envelope) -> None:
        self._take_encoders(envelope.message)
        self._emit_snapshot(envelope.log_time_ns)

    def _take_encoders(self, state: EncoderState | None) -> None:
        self._status = status_from_message(state) if state else None
        self._targets = targets_from_message(state) if state else None
        # The host's e-stop and busy text as published (older recordings: off, idle).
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
        """The feed starts (a replay's clock, a station's messages): the subclass's."""

    def estop(self) -> None:
        """No e-stop here (the subclass says what its key does)."""

    def clear_estop(self) -> None:
        pass

    def stop_motion(self) -> None:
        pass

    def close(self) -> None:
        for sub in self._subscriptions:
            sub.close()

    def snapshot(self) -> RobotSnapshot | None:
        return self.publisher.latest

    @property
    def estopped(self) -> bool:
        """No e-stop of its own here: the robot's (published) e-stop shows in the snapshots."""
        return False

    def refusal(self) -> ReadOnlyError:
        """The error a refused action carries (its text is the notice's); a replay and a watched
        station name themselves in theirs."""
        return ReadOnlyError("a read-only view: nothing is sent to a robot")

    def refuse(self, what: str) -> Future:
        """A robot action refused: the notice says nothing is sent (the future holds the error)."""
        future: Future = Future()
        error = self.refusal()
        self.publisher.emit(ActionEvent(what, "failed", str(error), type(error).__name__))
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
