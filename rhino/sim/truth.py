"""The simulator's ground-truth records: what the simulated arm really did.

`SimulatedRhino.ground_truth()` returns a `GroundTruth` snapshot (true angles
and counts beside the encoders, the tool pose, blocks, collisions, Hanoi
violations, switches); each `CollisionEvent` records a motor that stalled
against an obstacle. These are what no controller reports, so tests and the
app can check the controller against the truth.
"""

from __future__ import annotations

from dataclasses import dataclass

from rhino.sim.world import BlockState, HanoiViolation


@dataclass(frozen=True)
class CollisionEvent:
    time_ns: int
    motor: str
    obstacle: str
    tool_position_world_cm: tuple[float, float, float]


@dataclass(frozen=True)
class GroundTruth:
    """What the simulated arm really does, apart from what any controller reports."""

    time_ns: int
    true_angles_deg: tuple[float, ...]
    true_counts: dict[str, int]
    encoder_counts: dict[str, int]
    slip_counts: dict[str, int]
    tool_position_world_cm: tuple[float, float, float]
    pitch_deg: float
    roll_deg: float
    gripper_opening_cm: float
    held_block: str | None
    blocks: tuple[BlockState, ...]
    collisions: tuple[CollisionEvent, ...]
    violations: tuple[HanoiViolation, ...]
    hanoi_active: bool
    moving: tuple[str, ...]
    stalled: tuple[str, ...]
    limit_switch_closed: dict[str, bool]
