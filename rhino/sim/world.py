"""The simulated table top: blocks with pegs, stacking, dropping, Hanoi rules.

World frame, cm, z up, the table at z = 0. A block is a cube of side
`block_size_cm`; its position is the centre of its bottom face. The peg on
top is what the gripper closes on; blocks stack peg-in-hole, so a block set
on another rests `block_size_cm` higher.

Worked example: the default scene has the Hanoi tower at base 1, block 3 at
the bottom, so block 1's bottom face is two block sizes up.

>>> from rhino.config import load_default_config
>>> world = World.from_scene(load_default_config().scene)
>>> [(b.lab_number, round(b.position_world_cm[2], 2)) for b in world.tower_blocks()]
[(1, 7.6), (2, 3.8), (3, 0.0)]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rhino.config.sections import SceneConfig


@dataclass(frozen=True)
class BlockState:
    """One block as the camera and the UI see it (a snapshot)."""

    block_id: str
    position_world_cm: tuple[float, float, float]
    colour: str
    is_tower_block: bool
    lab_number: int | None
    size_cm: float
    held: bool


@dataclass(frozen=True)
class HanoiViolation:
    """A Tower of Hanoi rule broken while a run was on (lab 2, section 2.4)."""

    time_ns: int
    block_number: int
    rule: int
    message: str


@dataclass
class _Block:
    block_id: str
    x_cm: float
    y_cm: float
    z_cm: float
    colour: str
    lab_number: int | None
    held: bool = False

    def snapshot(self, size_cm: float) -> BlockState:
        return BlockState(
            block_id=self.block_id,
            position_world_cm=(self.x_cm, self.y_cm, self.z_cm),
            colour=self.colour,
            is_tower_block=self.lab_number is not None,
            lab_number=self.lab_number,
            size_cm=size_cm,
            held=self.held,
        )


class World:
    """Blocks on the table; not thread-safe by itself (the simulator locks)."""

    def __init__(self, scene: SceneConfig, blocks: list[_Block]) -> None:
        self.scene = scene
        self.blocks = blocks
        self.hanoi_active = False
        self.violations: list[HanoiViolation] = []

    @classmethod
    def from_scene(cls, scene: SceneConfig) -> World:
        """The tower blocks stacked at the start base (1 on top), then the single blocks."""
        s = scene.block_size_cm
        bx, by = scene.tower_bases_world_cm[scene.tower_start_base - 1]
        blocks = []
        for level, number in enumerate(range(scene.tower_block_count, 0, -1)):
            colour = scene.tower_colours[(number - 1) % len(scene.tower_colours)]
            blocks.append(_Block(f"tower{number}", bx, by, level * s, colour, number))
        for i, (x, y) in enumerate(scene.single_blocks_world_cm):
            colour = scene.single_colours[i % len(scene.single_colours)]
            blocks.append(_Block(f"single{i + 1}", x, y, 0.0, colour, None))
        return cls(scene, blocks)

    # ------------------------------------------------------------ queries
    def snapshot(self) -> tuple[BlockState, ...]:
        return tuple(b.snapshot(self.scene.block_size_cm) for b in self.blocks)

    def tower_blocks(self) -> list[BlockState]:
        towers = [b for b in self.snapshot() if b.is_tower_block]
        return sorted(towers, key=lambda b: b.lab_number or 0)

    def resting(self, exclude: _Block | None = None) -> list[_Block]:
        return [b for b in self.blocks if not b.held and b is not exclude]

    def block_at_tool(self, x_cm: float, y_cm: float, z_cm: float) -> _Block | None:
        """The resting block whose peg the tool point is at (between the open fingers)."""
        s = self.scene
        for b in self.resting():
            top = b.z_cm + s.block_size_cm
            near = math.hypot(x_cm - b.x_cm, y_cm - b.y_cm) <= s.peg_diameter_cm / 2 + 0.6
            if near and top - 0.2 <= z_cm <= top + s.peg_height_cm + 0.2:
                if not self._covered(b):
                    return b
        return None

    def _covered(self, block: _Block) -> bool:
        s = self.scene.block_size_cm
        return any(
            abs(o.x_cm - block.x_cm) < s and abs(o.y_cm - block.y_cm) < s and o.z_cm > block.z_cm + 0.5 * s
            for o in self.resting(exclude=block)
        )

    def tool_obstacle(self, x_cm: float, y_cm: float, z_cm: float, opening_cm: float) -> str | None:
        """What the tool point at (x, y, z) would be inside, or None if it is free.

        The table, a block's body, or a peg when the fingers are too closed to pass it.
        """
        if z_cm < 0.0:
            return "the table"
        s = self.scene
        half = s.block_size_cm / 2
        for b in self.resting():
            if abs(x_cm - b.x_cm) < half and abs(y_cm - b.y_cm) < half:
                if b.z_cm <= z_cm < b.z_cm + s.block_size_cm:
                    return f"block {b.block_id}"
                on_peg = math.hypot(x_cm - b.x_cm, y_cm - b.y_cm) < s.peg_diameter_cm / 2
                peg_top = b.z_cm + s.block_size_cm + s.peg_height_cm
                if on_peg and z_cm < peg_top and opening_cm < s.peg_diameter_cm and not self._covered(b):
                    return f"the peg of block {b.block_id}"
        return None

    def carried_obstacle(self, block: _Block, x_cm: float, y_cm: float, z_cm: float) -> str | None:
        """What a carried block with its bottom centre at (x, y, z) would run into."""
        if z_cm < -1e-9:
            return "the table"
        s = self.scene.block_size_cm
        for b in self.resting(exclude=block):
            overlap = abs(x_cm - b.x_cm) < s and abs(y_cm - b.y_cm) < s
            if overlap and z_cm < b.z_cm + s - 1e-9 and z_cm + s > b.z_cm:
                return f"block {b.block_id}"
        return None

    # ------------------------------------------------------------ changes
    def support_below(self, block: _Block) -> tuple[float, _Block | None]:
        """The height a dropped block lands at, and the block it lands on (None: table)."""
        s = self.scene.block_size_cm
        best_z, best = 0.0, None
        for b in self.resting(exclude=block):
            if abs(block.x_cm - b.x_cm) < s and abs(block.y_cm - b.y_cm) < s:
                top = b.z_cm + s
                if top <= block.z_cm + 1e-6 and top > best_z:
                    best_z, best = top, b
        return best_z, best

    def drop(self, block: _Block, time_ns: int) -> None:
        """Release a carried block: it falls onto whatever is below; check the Hanoi rules."""
        block.held = False
        z, below = self.support_below(block)
        block.z_cm = z
        if self.hanoi_active and block.lab_number is not None:
            self._check_hanoi(block, block.lab_number, below, time_ns)

    def _check_hanoi(self, block: _Block, n: int, below: _Block | None, time_ns: int) -> None:
        if below is None:
            d = min(math.hypot(block.x_cm - x, block.y_cm - y) for x, y in self.scene.tower_bases_world_cm)
            if d > self.scene.base_tolerance_cm:
                self.violations.append(
                    HanoiViolation(
                        time_ns,
                        n,
                        1,
                        f"block {n} set on the table at ({block.x_cm:.1f}, {block.y_cm:.1f}) cm, "
                        f"{d:.1f} cm from the nearest tower base (blocks may touch the table only "
                        "at the three bases)",
                    )
                )
        elif below.lab_number is not None and below.lab_number < n:
            self.violations.append(
                HanoiViolation(
                    time_ns,
                    n,
                    2,
                    f"block {n} put on block {below.lab_number} (no block may go on a "
                    "lower-numbered block)",
                )
            )

    def start_hanoi(self) -> None:
        """A Tower of Hanoi run begins: rule breaks from now on are flagged."""
        self.hanoi_active = True
        self.violations = []

    def stop_hanoi(self) -> None:
        self.hanoi_active = False
