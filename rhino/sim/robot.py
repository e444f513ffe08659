"""The simulated Rhino's body: six motors, encoders, limit switches, gripper, world.

Each motor has an encoder (the shaft, what a controller counts) and a true
link position (in the same counts). They move together until the tool runs
into the table or a block: then the link stops while the motor's clutch slips
for `sim.slip_counts` more counts, and the motor stalls. The slip is the
offset between counts and true joint angles that soft home keeps and hard
home clears (manual, lab 1, step 7). All positions are config counts
(Mark III counts); a Mark IV server scales them.

Worked example (virtual time): the waist at 130 counts/s needs 0.5 s for 65.

>>> from rhino.config import load_default_config
>>> from rhino.sim.clock import VirtualClock
>>> rhino = SimulatedRhino(load_default_config(), VirtualClock())
>>> rhino.add_relative("F", 65)
>>> rhino.advance_to_ns(500_000_000)
>>> round(rhino.position("F"), 6), rhino.is_moving("F")
(65.0, False)
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field, replace

from rhino.config import MOTOR_LETTERS, RobotConfig
from rhino.model.encoders import JOINT_MOTORS, encoder_model
from rhino.model.kinematics import ArmGeometry, fk
from rhino.sim.clock import NS_PER_S, RealClock, VirtualClock
from rhino.sim.fingers import Fingers
from rhino.sim.truth import CollisionEvent, GroundTruth
from rhino.sim.world import World, _Block

HARD_HOME_ORDER = ("E", "D", "B", "C", "F", "A")
ACCESSORY_MOTORS = ("G", "H")
ACCESSORY_SPEED_COUNTS_PER_S = 200.0
# The gripper's fingers meet at its closed counts: closing further pushes on them (and stalls).
GRIPPER_STOP = "the gripper's closed fingers"
# Steps of a hard home besides the motors' letters: the gripper closes or opens (Mark IV `HH`).
CLOSE_GRIPPER, OPEN_GRIPPER = "close gripper", "open gripper"


@dataclass
class _Motor:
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


class SimulatedRhino:
    """Motors and world, advanced in time by `advance_to_ns`; thread-safe."""

    def __init__(self, config: RobotConfig, clock: RealClock | VirtualClock) -> None:
        self.config = config
        self.clock = clock
        self.lock = threading.RLock()
        self.geometry = ArmGeometry.from_table(config.dh)
        self.fingers = Fingers.of(config)
        model = encoder_model(config)
        self._inverse = [list(map(float, row)) for row in model.inverse]
        self._gain = [float(g) for g in model.gain]
        self._home_sums = [float(h) for h in model.home_sums_deg]
        speeds = {m: config.motors[m].speed_counts_per_s for m in JOINT_MOTORS}
        speeds[config.gripper.motor] = config.gripper.speed_counts_per_s
        self.motors = {m: _Motor(m, speeds.get(m, 100.0)) for m in MOTOR_LETTERS}
        # The controllers' accessory ports G and H: motors with nothing on them (no switch, no link).
        self.accessories = {m: _Motor(m, ACCESSORY_SPEED_COUNTS_PER_S) for m in ACCESSORY_MOTORS}
        self.world = World.from_scene(config.scene)
        self.time_ns = clock.now_ns()
        self.collisions: list[CollisionEvent] = []
        self.held: _Block | None = None
        self._held_offset = (0.0, 0.0, 0.0)
        self._homing: list[str] = []
        self.homing_failed: str | None = None
        # Why it failed: "stalled" or "switch not found".
        self.homing_failure: str | None = None
        # Limit switches that never close (a cut wire): a hard home does not find them.
        self.broken_switches: set[str] = set()
        # Called before the body is read or moved, so bytes in flight act first.
        self.before_access: Callable[[], None] | None = None
        self.processing = False

    # ------------------------------------------------------------ geometry
    def _angles(self, pos: dict[str, float]) -> list[float]:
        scaled = [pos[m] / g + h for m, g, h in zip(JOINT_MOTORS, self._gain, self._home_sums, strict=True)]
        return [sum(a * c for a, c in zip(row, scaled, strict=True)) for row in self._inverse]

    def _opening_cm(self, gripper_counts: float) -> float:
        return self.fingers.opening_cm(gripper_counts)

    def _tool(self, pos: dict[str, float]) -> tuple[tuple[float, float, float], float, float]:
        pose = fk(self.geometry, self._angles(pos))
        bx, by, bz = self.config.base_origin_cm
        x, y, z = pose.position_cm
        return (x + bx, y + by, z + bz), pose.pitch_deg, pose.roll_deg

    def _obstacle(self, pos: dict[str, float]) -> str | None:
        (x, y, z), _, _ = self._tool(pos)
        opening = self._opening_cm(pos[self.config.gripper.motor])
        if self.held is not None:
            ox, oy, oz = self._held_offset
            return self.world.carried_obstacle(self.held, x + ox, y + oy, z + oz)
        return self.world.tool_obstacle(x, y, z, opening)

    def motor(self, letter: str) -> _Motor:
        """Motor A-F, or accessory port G or H."""
        return self.motors[letter] if letter in self.motors else self.accessories[letter]

    # ------------------------------------------------------------ commands
    def _sync(self) -> None:
        # While a link feeds bytes it has set the time itself: no re-entry.
        if self.processing:
            return
        if self.before_access is not None:
            self.before_access()
        self.advance_to_ns(self.clock.now_ns())

    def _begin(self, m: _Motor) -> None:
        # slip_run is kept: pushing again into the same obstacle slips no further.
        m.stalled = False
        m.blocked_by = None
        m.moving = abs(m.target - m.encoder) > 1e-9

    def add_relative(self, letter: str, counts: float) -> None:
        """Mark III style: add to the motor's steps to go and run at once."""
        with self.lock:
            m = self.motor(letter)
            base = m.target if m.moving or m.stalled else m.encoder
            m.target = base + counts
            self._begin(m)

    def set_target(self, letter: str, counts: float) -> None:
        """Mark IV style: set the target; the motor runs when started."""
        with self.lock:
            self.motor(letter).target = counts

    def start(self, letters: tuple[str, ...] | None = None) -> None:
        with self.lock:
            for letter in letters or MOTOR_LETTERS:
                self._begin(self.motor(letter))

    def stop(self, letters: tuple[str, ...] | None = None) -> None:
        """Halt now: each target becomes where the motor is."""
        with self.lock:
            self._homing = [] if letters is None else self._homing
            for letter in letters or (*MOTOR_LETTERS, *ACCESSORY_MOTORS):
                m = self.motor(letter)
                m.target = m.encoder
                m.moving = False
                if letter == self.config.gripper.motor and self.held is not None:
                    # The fingers rest on the held peg, no longer pushing: no stall to report
                    # (a Mark IV pushed "motor A stalled" on the next ungrip after an e-stop).
                    m.stalled = False

    def reset(self) -> None:
        """Mark III `Q`: stop everything and forget steps to go and errors."""
        with self.lock:
            self.stop()
            for m in self.motors.values():
                m.stalled = False

    def begin_hard_home(self, order: tuple[str, ...] = HARD_HOME_ORDER, gripper: bool = False) -> None:
        """Mark IV `HH`: find each limit switch in `order` and zero there; with `gripper`
        the gripper closes first and opens at the end (and when a motor fails)."""
        with self.lock:
            self.homing_failed = None
            self.homing_failure = None
            steps = list(order)
            self._homing = [CLOSE_GRIPPER, *steps, OPEN_GRIPPER] if gripper else steps
            self._next_homing_motor()

    def set_speed_fraction(self, letter: str, fraction: float) -> None:
        """Run the motor at this fraction of its configured speed from now on."""
        with self.lock:
            self.motors[letter].speed_fraction = max(0.0, fraction)

    def set_encoder(self, letter: str, counts: float) -> None:
        """Mark IV `AC`: the encoder reads `counts` here (the link does not move)."""
        with self.lock:
            m = self.motors[letter]
            m.target += counts - m.encoder
            m.encoder = counts

    def soft_home(self) -> None:
        """Mark IV `HG`: every motor to encoder 0 (wherever that really is)."""
        with self.lock:
            for m in self.motors.values():
                m.target = 0.0
                self._begin(m)

    def _next_homing_motor(self) -> None:
        while self._homing:
            step = self._homing[0]
            if step in (CLOSE_GRIPPER, OPEN_GRIPPER):
                g = self.config.gripper
                m = self.motors[g.motor]
                m.target = g.closed_counts if step == CLOSE_GRIPPER else g.open_counts
            else:
                m = self.motors[step]
                # Drive the link onto its switch: the firmware finds it, whatever the counts say.
                m.target = m.encoder - m.true
            self._begin(m)
            if m.moving:
                return
            if step not in (CLOSE_GRIPPER, OPEN_GRIPPER) and step in self.broken_switches:
                self._homing_failed(step, "switch not found")
                continue
            if step not in (CLOSE_GRIPPER, OPEN_GRIPPER):
                self._zero(m)
            self._homing.pop(0)

    def _homing_failed(self, letter: str, why: str) -> None:
        """Stop the hard home; the gripper still opens if it was closed for it."""
        self.homing_failed, self.homing_failure = letter, why
        self._homing = [OPEN_GRIPPER] if OPEN_GRIPPER in self._homing[1:] else []

    def _zero(self, m: _Motor) -> None:
        m.encoder = m.true = m.target = 0.0
        m.slip_run = 0.0

    @property
    def homing(self) -> bool:
        return bool(self._homing)

    # ------------------------------------------------------------ readings
    def position(self, letter: str) -> float:
        with self.lock:
            self._sync()
            return self.motor(letter).encoder

    def steps_to_go(self, letter: str) -> int:
        """Whole counts still to go (a stalled motor keeps its steps to go)."""
        with self.lock:
            self._sync()
            m = self.motor(letter)
            if not (m.moving or m.stalled):
                return 0
            return int(math.ceil(abs(m.target - m.encoder) - 1e-9))

    def is_moving(self, letter: str) -> bool:
        with self.lock:
            self._sync()
            return self.motor(letter).moving or (self.homing and letter in self._homing)

    def switch_closed(self, letter: str) -> bool:
        with self.lock:
            self._sync()
            if letter not in self.motors or letter in self.broken_switches:
                return False  # an accessory port has no switch; a broken one never closes
            return abs(self.motors[letter].true) <= self.config.sim.switch_halfwidth_counts

    # ------------------------------------------------------------ physics
    def advance_to_ns(self, t_ns: int) -> None:
        """Integrate motion up to time t (steps of at most `sim.step_s`)."""
        with self.lock:
            step_ns = int(self.config.sim.step_s * NS_PER_S)
            while self.time_ns < t_ns:
                motors = (*self.motors.values(), *self.accessories.values())
                if not any(m.moving for m in motors) and not self._homing:
                    self.time_ns = t_ns
                    return
                dt_ns = min(step_ns, t_ns - self.time_ns)
                self.time_ns += dt_ns
                self._step(dt_ns / NS_PER_S)

    def _step(self, dt_s: float) -> None:
        deltas = {}
        for m in self.motors.values():
            if m.moving:
                d = m.target - m.encoder
                limit = m.speed_counts_per_s * m.speed_fraction * dt_s
                deltas[m.letter] = max(-limit, min(limit, d))
        current = {k: m.true for k, m in self.motors.items()}
        gripper = self.config.gripper.motor
        if gripper in deltas:
            deltas = self._gripper_step(deltas, current)
        fingers_meet = gripper in deltas and self._beyond_closed(current[gripper] + deltas[gripper])
        if fingers_meet and self.fingers.short_of_closed(current[gripper]):
            # Short of closed: the fingers meet exactly at the closed counts this step (wherever
            # the step boundary falls); pushing on from there slips, in the steps after.
            deltas[gripper] = self.config.gripper.closed_counts - current[gripper]
            fingers_meet = False
        blocked = self._blocked(deltas, current)
        if fingers_meet:
            blocked.setdefault(gripper, GRIPPER_STOP)
        self._step_accessories(dt_s)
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

    def _step_accessories(self, dt_s: float) -> None:
        for m in self.accessories.values():
            if m.moving:
                limit = m.speed_counts_per_s * dt_s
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
            m.moving = False
            m.stalled = True
            if obstacle == GRIPPER_STOP:
                return  # the fingers closed on nothing: a stall, but no collision
            tool, _, _ = self._tool({k: mm.true for k, mm in self.motors.items()})
            self.collisions.append(CollisionEvent(self.time_ns, m.letter, obstacle, tool))

    def _gripper_step(self, deltas: dict[str, float], current: dict[str, float]) -> dict[str, float]:
        """Close on a peg (grasp and stop), or open and drop what is held.

        The fingers stop exactly where they touch the peg (its diameter apart), not at
        the last integration step before it: where a step boundary falls depends on
        when the simulator was read, and the grip must not.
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

    def _homing_step(self) -> None:
        step = self._homing[0]
        gripper_step = step in (CLOSE_GRIPPER, OPEN_GRIPPER)
        m = self.motors[self.config.gripper.motor if gripper_step else step]
        if m.moving:
            return
        if m.stalled and step != CLOSE_GRIPPER:  # closing stops on the fingers: no failure
            self._homing_failed(m.letter, "stalled")
        elif not gripper_step and step in self.broken_switches:
            self._homing_failed(step, "switch not found")
        else:
            if not gripper_step:
                self._zero(m)
            self._homing.pop(0)
        self._next_homing_motor()

    # ------------------------------------------------------------ truth
    def ground_truth(self) -> GroundTruth:
        """A snapshot of the true state, now."""
        with self.lock:
            self._sync()
            true = {k: m.true for k, m in self.motors.items()}
            tool, pitch, roll = self._tool(true)
            return GroundTruth(
                time_ns=self.time_ns,
                true_angles_deg=tuple(self._angles(true)),
                true_counts={k: int(round(v)) for k, v in true.items()},
                encoder_counts={k: int(round(m.encoder)) for k, m in self.motors.items()},
                slip_counts={k: int(round(m.encoder - m.true)) for k, m in self.motors.items()},
                tool_position_world_cm=tool,
                pitch_deg=pitch,
                roll_deg=roll,
                gripper_opening_cm=self._opening_cm(true[self.config.gripper.motor]),
                held_block=self.held.block_id if self.held else None,
                blocks=self.world.snapshot(),
                collisions=tuple(self.collisions),
                violations=tuple(self.world.violations),
                hanoi_active=self.world.hanoi_active,
                moving=tuple(k for k, m in self.motors.items() if m.moving),
                stalled=tuple(k for k, m in self.motors.items() if m.stalled),
                limit_switch_closed={
                    k: abs(m.true) <= self.config.sim.switch_halfwidth_counts for k, m in self.motors.items()
                },
            )

    def reset_scene(self, start_base: int, block_count: int,
                    single_blocks_world_cm: tuple[tuple[float, float], ...] | None = None) -> str | None:
        """Restack the tower: `block_count` blocks at `start_base`, the single blocks where the
        scene has them (or at `single_blocks_world_cm`), nothing held. Returns why not (nothing
        changed), or None. The arm stays."""
        with self.lock:
            self._sync()
            scene = replace(self.config.scene, tower_start_base=start_base, tower_block_count=block_count)
            if single_blocks_world_cm is not None:
                scene = replace(scene, single_blocks_world_cm=tuple(single_blocks_world_cm))
            world = World.from_scene(scene)
            true = {k: m.true for k, m in self.motors.items()}
            (x, y, z), _, _ = self._tool(true)
            inside = world.tool_obstacle(x, y, z, self._opening_cm(true[self.config.gripper.motor]))
            if inside is not None:
                return f"the gripper is in the way (it would be inside {inside}): soft home first, then reset"
            self.world, self.held = world, None
            return None

    def start_hanoi(self) -> None:
        """Begin a Tower of Hanoi run: violations are flagged from now on (and cleared)."""
        with self.lock:
            self._sync()
            self.world.start_hanoi()

    def stop_hanoi(self) -> None:
        with self.lock:
            self._sync()
            self.world.stop_hanoi()
