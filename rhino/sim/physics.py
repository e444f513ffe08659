"""One integration step of the simulated body (a mixin of `SimulatedRhino`): motion, contact, slip, grip.

`_step(start_ns)` moves every running motor by at most its speed x the step, checks
the new tool point (or the carried block) against the world, lets a blocked
motor's clutch slip up to `sim.slip_counts` and then stalls it (a collision),
closes the fingers on a peg or opens them off it, and carries the held block.
The steps always have the time grid's one length (`rhino.sim.grid`): where a
contact falls must not depend on when the simulator was read. Only a motor's
first step after it starts from rest is shorter: it runs from its command's
time (`_Motor.start_ns`) to the step's end, no earlier (a host that times
its moves, the Mark III's, sees no motion before its command), and that time
is the command's, not a read's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from rhino.sim.clock import NS_PER_S
from rhino.sim.truth import CollisionEvent

if TYPE_CHECKING:
    from rhino.config import RobotConfig
    from rhino.sim.fingers import Fingers
    from rhino.sim.world import World, _Block

# The gripper's fingers meet at its closed counts: closing further pushes on them (and stalls).
GRIPPER_STOP = "the gripper's closed fingers"


@dataclass
class _Motor:
    """One motor's state, in config counts: its encoder, its link's true position, its target."""

    letter: str
    speed_counts_per_s: float
    encoder: float = 0.0
    true: float = 0.0
    target: float = 0.0
    moving: bool = False
    stalled: bool = False
    slip_run: float = 0.0
    blocked_by: str | None = field(default=None)
    # The fraction of its speed the motor runs at (the Mark IV's speed percentages, MC's coordination).
    speed_fraction: float = 1.0
    # Counts moved freely since the last slip: the slip is forgiven only once the motor is clear
    # (a tool pushed into the table while another motor slides it along keeps slipping).
    free_run: float = 0.0
    # When it last started from rest (ns): its first step runs from then, not from the step's start.
    start_ns: int = 0


class StepPhysics:
    """`_step` and its parts; the body's state (motors, world, held block) is `SimulatedRhino`'s."""

    # The body's state and geometry, which SimulatedRhino sets (declared for the type checker).
    config: RobotConfig
    fingers: Fingers
    motors: dict[str, _Motor]
    accessories: dict[str, _Motor]
    world: World
    held: _Block | None
    collisions: list[CollisionEvent]
    time_ns: int
    _homing: list[str]

    if TYPE_CHECKING:
        def _tool(self, pos: dict[str, float]) -> tuple[tuple[float, float, float], float, float]: ...
        def _obstacle(self, pos: dict[str, float]) -> str | None: ...
        def _homing_step(self) -> None: ...

    def _run_s(self, m: _Motor, start_ns: int) -> float:
        """How long `m` runs in the step from `start_ns` to `time_ns` (less if it started in it)."""
        return (self.time_ns - max(start_ns, m.start_ns)) / NS_PER_S

    def _step(self, start_ns: int) -> None:
        """Move the world on by the grid step from `start_ns` to `time_ns`."""
        deltas = {}
        for m in self.motors.values():
            if m.moving:
                d = m.target - m.encoder
                limit = m.speed_counts_per_s * m.speed_fraction * self._run_s(m, start_ns)
                deltas[m.letter] = max(-limit, min(limit, d))
        current = {k: m.true for k, m in self.motors.items()}
        gripper = self.config.gripper.motor
        if gripper in deltas:
            deltas = self._gripper_step(deltas, current)
        fingers_meet = gripper in deltas and self._beyond_closed(current[gripper] + deltas[gripper])
        if fingers_meet and self.fingers.short_of_closed(current[gripper]):
            # Short of closed: the fingers meet exactly at the closed counts this step (wherever
            # in the step that falls); pushing on from there slips, in the steps after.
            deltas[gripper] = self.config.gripper.closed_counts - current[gripper]
            fingers_meet = False
        blocked = self._blocked(deltas, current)
        if fingers_meet:
            blocked.setdefault(gripper, GRIPPER_STOP)
        self._step_accessories(start_ns)
        for letter, delta in deltas.items():
            m = self.motors[letter]
            if letter in blocked:
                self._slip(m, delta, blocked[letter])
            else:
                m.encoder += delta
                m.true += delta
                m.free_run += abs(delta)
                if m.free_run >= self.config.sim.slip_counts:
                    m.slip_run = 0.0
            if m.moving and abs(m.target - m.encoder) <= 1e-9:
                m.encoder = m.target
                m.moving = False
        if self.held is not None:
            (x, y, z), _, _ = self._tool({k: m.true for k, m in self.motors.items()})
            ox, oy, oz = self._held_offset
            self.held.x_cm, self.held.y_cm, self.held.z_cm = x + ox, y + oy, z + oz
        if self._homing:
            self._homing_step()

    def _beyond_closed(self, gripper_counts: float) -> bool:
        return self.fingers.beyond_closed(gripper_counts)

    def _step_accessories(self, start_ns: int) -> None:
        for m in self.accessories.values():
            if m.moving:
                limit = m.speed_counts_per_s * self._run_s(m, start_ns)
                m.encoder += max(-limit, min(limit, m.target - m.encoder))
                m.true = m.encoder
                if abs(m.target - m.encoder) <= 1e-9:
                    m.moving = False

    def _blocked(self, deltas: dict[str, float], current: dict[str, float]) -> dict[str, str]:
        trial = dict(current)
        for letter, delta in deltas.items():
            trial[letter] += delta
        if not deltas or self._obstacle(trial) is None:
            return {}
        blocked = {}
        for letter, delta in deltas.items():
            alone = dict(current)
            alone[letter] += delta
            hit = self._obstacle(alone)
            if hit is not None:
                blocked[letter] = hit
        if not blocked:
            hit = self._obstacle(trial) or "an obstacle"
            return {letter: hit for letter in deltas}
        rest = dict(current)
        for letter, delta in deltas.items():
            if letter not in blocked:
                rest[letter] += delta
        hit = self._obstacle(rest)
        if hit is not None:
            return {letter: hit for letter in deltas}
        return blocked

    def _slip(self, m: _Motor, delta: float, obstacle: str) -> None:
        m.blocked_by = obstacle
        m.free_run = 0.0
        slip_left = self.config.sim.slip_counts - m.slip_run
        if slip_left > 1e-9:
            used = max(-slip_left, min(slip_left, delta))
            m.encoder += used
            m.slip_run += abs(used)
        if m.slip_run >= self.config.sim.slip_counts - 1e-9:
            if abs(m.target - m.encoder) <= 1e-9:
                # The slip took the motor just to its target: its move is over, it pushes on
                # nothing, so no stall (a host sees the move complete). The counts are off the
                # arm, as after every slip; the next move against the obstacle stalls at once.
                m.moving = False
                return
            m.moving = False
            m.stalled = True
            if obstacle == GRIPPER_STOP:
                return  # the fingers closed on nothing: a stall, but no collision
            tool, _, _ = self._tool({k: mm.true for k, mm in self.motors.items()})
            self.collisions.append(CollisionEvent(self.time_ns, m.letter, obstacle, tool))

    def _gripper_step(self, deltas: dict[str, float], current: dict[str, float]) -> dict[str, float]:
        """Close on a peg (grasp and stop), or open and drop what is held.

        The fingers stop exactly where they touch the peg (its diameter apart), not at
        the last integration step before it: the grip depends on the peg, not on the
        time grid's step length.
        """
        letter = self.config.gripper.motor
        m = self.motors[letter]
        fingers = self.fingers
        new_opening = fingers.opening_cm(m.true + deltas[letter])
        if new_opening < fingers.peg_cm and fingers.closes(deltas[letter]):
            if self.held is None:
                (x, y, z), _, _ = self._tool(current)
                block = self.world.block_at_tool(x, y, z)
                if block is not None:
                    block.held = True
                    self.held = block
                    # Closing fingers centre the peg between them: the block slides under the tool.
                    # (Keeping the offset let it wander a little further with every carry.)
                    self._held_offset = (0.0, 0.0, block.z_cm - z)
                    block.x_cm, block.y_cm = x, y
            if self.held is not None:
                # On the peg (just gripped, or closing again on the one held): stop there.
                contact = fingers.counts_at(fingers.peg_cm)
                if (contact - m.true) * deltas[letter] > 0:
                    m.encoder += contact - m.true
                    m.true = contact
                    current[letter] = contact
                m.moving = False
                m.stalled = True  # the fingers stop on the peg; not an error
                return {k: v for k, v in deltas.items() if k != letter}
        if self.held is not None and new_opening > fingers.release_opening_cm:
            block, self.held = self.held, None
            self.world.drop(block, self.time_ns)
        return deltas
