"""The simulated Rhino's body: six motors, encoders, limit switches, gripper, world.

Each motor has an encoder (the shaft, what a controller counts) and a true
link position (in the same counts). They move together until the tool runs
into the table or a block: then the link stops while the motor's clutch slips
for `sim.slip_counts` more counts, and the motor stalls. The slip is the
offset between counts and true joint angles that soft home keeps and hard
home clears (manual, lab 1, step 7). All positions are config counts
(Mark III counts); a Mark IV server scales them.

Time moves in whole steps on a fixed grid (`rhino.sim.grid`, the step in
`rhino.sim.physics`): a read sees the world at the grid's last point at or
before now and changes nothing, and a command first brings the world up to
its own time, so for a given sequence of commands and their times the world
is the same however often, and whenever, it is read.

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

import functools
import math
import threading
from collections.abc import Callable
from dataclasses import replace

from rhino.config import MOTOR_LETTERS, RobotConfig
from rhino.model.encoders import JOINT_MOTORS, encoder_model
from rhino.model.kinematics import ArmGeometry, fk
from rhino.sim.clock import RealClock, VirtualClock
from rhino.sim.fingers import Fingers
from rhino.sim.grid import TimeGrid
from rhino.sim.physics import StepPhysics, _Motor
from rhino.sim.truth import CollisionEvent, GroundTruth
from rhino.sim.world import World, _Block

HARD_HOME_ORDER = ("E", "D", "B", "C", "F", "A")
ACCESSORY_MOTORS = ("G", "H")
ACCESSORY_SPEED_COUNTS_PER_S = 200.0
# Steps of a hard home besides the motors' letters: the gripper closes or opens (Mark IV `HH`).
CLOSE_GRIPPER, OPEN_GRIPPER = "close gripper", "open gripper"
# Closer than this to a switch's edge is on it (float sums of a motion's steps).
_ON_EDGE_COUNTS = 1e-9


def _command(method: Callable[..., None]) -> Callable[..., None]:
    """A command: the world first catches up with now (bytes in flight act first), so the
    command acts from the next grid step on, whenever the body was last read."""

    @functools.wraps(method)
    def run(self: SimulatedRhino, *args, **kwargs) -> None:
        with self.lock:
            self._sync()
            method(self, *args, **kwargs)

    return run


class SimulatedRhino(StepPhysics):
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
        self.grid = TimeGrid.of(config)
        # The grid point the world stands at: commands act from the next step on.
        self.time_ns = self.grid.at_or_before_ns(clock.now_ns())
        # The time it was last advanced to (off the grid): what a command that starts a motor is timed by.
        self.now_ns = clock.now_ns()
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
        if not m.moving:
            m.start_ns = self.now_ns  # from rest: it runs from the command's time on
        m.moving = abs(m.target - m.encoder) > 1e-9

    @_command
    def add_relative(self, letter: str, counts: float) -> None:
        """Mark III style: add to the motor's steps to go and run at once."""
        with self.lock:
            m = self.motor(letter)
            base = m.target if m.moving or m.stalled else m.encoder
            m.target = base + counts
            self._begin(m)

    @_command
    def set_target(self, letter: str, counts: float) -> None:
        """Mark IV style: set the target; the motor runs when started."""
        with self.lock:
            self.motor(letter).target = counts

    @_command
    def start(self, letters: tuple[str, ...] | None = None) -> None:
        with self.lock:
            for letter in letters or MOTOR_LETTERS:
                self._begin(self.motor(letter))

    @_command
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

    @_command
    def reset(self) -> None:
        """Mark III `Q`: stop everything and forget steps to go and errors."""
        with self.lock:
            self.stop()
            for m in self.motors.values():
                m.stalled = False

    @_command
    def begin_hard_home(self, order: tuple[str, ...] = HARD_HOME_ORDER, gripper: bool = False) -> None:
        """Mark IV `HH`: find each limit switch in `order` and zero there; with `gripper`
        the gripper closes first and opens at the end (and when a motor fails)."""
        with self.lock:
            self.homing_failed = None
            self.homing_failure = None
            steps = list(order)
            self._homing = [CLOSE_GRIPPER, *steps, OPEN_GRIPPER] if gripper else steps
            self._next_homing_motor()

    @_command
    def set_speed_fraction(self, letter: str, fraction: float) -> None:
        """Run the motor at this fraction of its configured speed from now on."""
        with self.lock:
            self.motors[letter].speed_fraction = max(0.0, fraction)

    @_command
    def set_encoder(self, letter: str, counts: float) -> None:
        """Mark IV `AC`: the encoder reads `counts` here (the link does not move)."""
        with self.lock:
            m = self.motors[letter]
            m.target += counts - m.encoder
            m.encoder = counts

    @_command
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
            return self._on_switch(self.motors[letter])

    def _on_switch(self, m: _Motor) -> bool:
        """The link is within the switch's half-width of its true 0 (edges included: a true
        position is a float sum of steps, and an edge must not be in or out by its rounding)."""
        return abs(m.true) <= self.config.sim.switch_halfwidth_counts + _ON_EDGE_COUNTS

    # ------------------------------------------------------------ physics
    def advance_to_ns(self, t_ns: int) -> None:
        """Integrate motion up to the time grid's last point at or before t (see `rhino.sim.grid`)."""
        with self.lock:
            end_ns = self.grid.at_or_before_ns(t_ns)
            while self.time_ns < end_ns:
                motors = (*self.motors.values(), *self.accessories.values())
                if not any(m.moving for m in motors) and not self._homing:
                    self.time_ns = end_ns  # nothing moves: the world is the same at every point
                    break
                start_ns = self.time_ns
                self.time_ns = self.now_ns = start_ns + self.grid.step_ns
                self._step(start_ns)
            self.now_ns = max(self.now_ns, t_ns, self.time_ns)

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
                    k: self._on_switch(m) for k, m in self.motors.items()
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
