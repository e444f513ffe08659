"""What the app sees of a robot: `RobotSnapshot`s and `ActionEvent`s, from one publisher.

The live `RobotService` and the replay stand-in both build their snapshots
with a `SnapshotPublisher` (joint angles and the tool pose derived from the
counts the same way) and both satisfy `RobotLink`, the surface the app and
the run engine drive, so a view cannot tell live from replay.

>>> from rhino.config import load_default_config
>>> from rhino.controller import ControllerStatus
>>> pub = SnapshotPublisher(load_default_config())
>>> seen = []; pub.add_listener(seen.append)
>>> status = ControllerStatus(counts={m: 0 for m in "ABCDEF"})
>>> snap = pub.publish(5, status, estopped=False)
>>> snap.angles_deg, len(seen)
((0.0, 125.0, -125.0, 0.0, 0.0), 1)
>>> _ = pub.publish(6, status, estopped=False); len(seen)  # the same state: nobody is told
1
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Protocol

from rhino.config import MOTOR_LETTERS, RobotConfig
from rhino.controller import ControllerStatus
from rhino.errors import RhinoError
from rhino.model.arm import Arm, WorldPose
from rhino.model.encoders import JOINT_MOTORS, counts_to_angles
from rhino.topics.bus import deliver


class WorldTruth(Protocol):
    """A snapshot's truth: `rhino.sim.GroundTruth` on the simulator, a stand-in from `/sim/world` in a replay."""

    @property
    def true_angles_deg(self) -> tuple[float, ...]: ...
    @property
    def blocks(self) -> Sequence[object]: ...
    @property
    def held_block(self) -> str | None: ...
    @property
    def collisions(self) -> Sequence[object]: ...
    @property
    def violations(self) -> Sequence[object]: ...


@dataclass(frozen=True)
class RobotSnapshot:
    """The robot as the app shows it: reported status, derived pose, targets, truth."""

    time_ns: int
    status: ControllerStatus
    targets: dict[str, int]
    angles_deg: tuple[float, ...]
    pose: WorldPose | None
    estopped: bool
    busy: str | None
    truth: WorldTruth | None = None  # on the simulator

    def same_state(self, other: RobotSnapshot | None) -> bool:
        """Equal but for the time: nothing a view shows has changed."""
        if other is None:
            return False
        if (self.status, self.targets, self.estopped, self.busy) != (
            other.status, other.targets, other.estopped, other.busy
        ):
            return False
        a, b = self.truth, other.truth
        if a is None or b is None:
            return a is b
        return (a.true_angles_deg, a.blocks, a.held_block, len(a.collisions), len(a.violations)) == (
            b.true_angles_deg, b.blocks, b.held_block, len(b.collisions), len(b.violations)
        )


@dataclass(frozen=True)
class ActionEvent:
    """An action started, finished or failed (`error` set)."""

    name: str
    phase: str  # "started" | "done" | "failed"
    error: str | None = None
    error_type: str | None = None


Listener = Callable[[object], None]


class SnapshotPublisher:
    """Builds snapshots from a status and tells the listeners of each one that changed.

    Listeners get `RobotSnapshot` and `ActionEvent` objects on the caller's
    thread; one that raises is logged and counted (`listener_errors`), the
    others still hear.
    """

    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        self.arm = Arm(config)
        self.latest: RobotSnapshot | None = None
        self.listener_errors = 0
        self._listeners: list[Listener] = []

    def add_listener(self, callback: Listener) -> None:
        self._listeners.append(callback)

    def emit(self, event: object) -> None:
        self.listener_errors += deliver(list(self._listeners), event, "a robot listener")

    def publish(
        self,
        time_ns: int,
        status: ControllerStatus,
        *,
        estopped: bool,
        targets: Mapping[str, int] | None = None,
        busy: str | None = None,
        truth: WorldTruth | None = None,
    ) -> RobotSnapshot:
        """The snapshot of `status` (targets default to the counts); listeners hear of changes."""
        angles = tuple(counts_to_angles(self.config, {m: status.counts.get(m, 0) for m in JOINT_MOTORS}))
        try:
            pose = self.arm.fk(angles)
        except RhinoError:
            pose = None
        given = dict(targets or {})
        all_targets = {m: given.get(m, status.counts.get(m, 0)) for m in MOTOR_LETTERS}
        snap = RobotSnapshot(time_ns, status, all_targets, angles, pose, estopped, busy, truth)
        previous, self.latest = self.latest, snap
        # Polls repeat the same state: listeners hear only of changes (an idle robot is quiet).
        if not snap.same_state(previous):
            self.emit(snap)
        return snap


class RobotLink(Protocol):
    """The robot as the app and the run engine drive it: live (`RobotService`) or replayed.

    Every action returns a Future that fails with the reason it was not done.
    """

    config: RobotConfig
    arm: Arm

    @property
    def estopped(self) -> bool: ...
    def add_listener(self, callback: Listener) -> None: ...
    def start(self) -> None: ...
    def close(self) -> None: ...
    def snapshot(self) -> RobotSnapshot | None: ...
    def jog(self, motor: str, counts: int) -> Future: ...
    def move_to(self, targets: Mapping[str, int]) -> Future: ...
    def move_to_angles(self, angles_deg: Sequence[float]) -> Future: ...
    def grip(self) -> Future: ...
    def ungrip(self) -> Future: ...
    def hard_home(self) -> Future: ...
    def soft_home(self) -> Future: ...
    def reconnect(self) -> Future: ...
    def estop(self) -> None: ...
    def clear_estop(self) -> None: ...
    def stop_motion(self) -> None: ...


__all__ = ["ActionEvent", "Listener", "RobotLink", "RobotSnapshot", "SnapshotPublisher"]
