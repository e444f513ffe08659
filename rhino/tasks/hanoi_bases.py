"""Where the three tower bases are: taught with the pendant, or computed through IK.

A base is either taught, as lab 2 step 4 records it (the encoder counts B..F
with the gripper on the peg of the bottom, middle and top block of a tower
standing there; optionally a clear position `above`), or computed from world
coordinates (x, y cm) through IK. `resolve_positions` turns the bases into
every encoder target a run needs, before anything moves, so an unreachable
base, two bases too close for their blocks, or one on the robot's own base
(`check_base_layout`) is refused with no motion sent.

Heights (world cm, table z = 0): the gripper closes on the middle of a peg, so
a block at level k (1 = on the table) is gripped at
z = (k - 1) * block + block + peg / 2; it is released 0.5 cm higher (it drops
onto the block below); the clear height keeps a carried block 3 cm above a
tower of n - 1 blocks.

Saved as TOML, atomically:

    pitch_deg = 0.0
    roll_deg = 0.0
    [base1]
    x_cm = 41.0
    y_cm = -4.0
    [base2]
    bottom = { B = 0, C = -12, D = -310, E = 420, F = 170 }
    middle = { ... }
    top = { ... }

>>> from rhino.config import load_default_config
>>> cfg = load_default_config()
>>> bases = default_bases(cfg.scene)
>>> parse_bases(bases_to_toml(bases)) == bases
True
>>> pos = resolve_positions(bases, cfg, 3)
>>> sorted(pos.grip[0][0])        # base 1, bottom level: counts of the five joint motors
['B', 'C', 'D', 'E', 'F']
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from rhino.config import RobotConfig
from rhino.config.sections import SceneConfig
from rhino.errors import RhinoError
from rhino.files import parse_toml, read_text_file, save_text_file
from rhino.model.arm import Arm
from rhino.model.encoders import JOINT_MOTORS
from rhino.model.urdf import LinkShapes
from rhino.tasks.hanoi import HanoiError, three

LEVEL_NAMES = ("bottom", "middle", "top")
RELEASE_LIFT_CM = 0.5
CLEARANCE_CM = 3.0

Counts = tuple[tuple[str, int], ...]


def _counts(mapping: Mapping[str, int]) -> Counts:
    return tuple((m, int(mapping[m])) for m in JOINT_MOTORS)


@dataclass(frozen=True)
class TaughtBase:
    """Encoder counts with the gripper on the pegs of the bottom, middle and top blocks."""

    levels: tuple[Counts, ...]
    above: Counts | None = None

    @staticmethod
    def of(levels: list[Mapping[str, int]], above: Mapping[str, int] | None = None) -> TaughtBase:
        return TaughtBase(tuple(_counts(c) for c in levels), _counts(above) if above else None)


@dataclass(frozen=True)
class ComputedBase:
    """A base at world (x, y) cm; its targets come from IK."""

    x_cm: float
    y_cm: float


@dataclass(frozen=True)
class TowerBases:
    bases: tuple[TaughtBase | ComputedBase, TaughtBase | ComputedBase, TaughtBase | ComputedBase]
    pitch_deg: float = 0.0  # for computed bases: 0 = gripper pointing down
    roll_deg: float = 0.0
    source: str = "the simulator's scene, through IK"

    def __eq__(self, other: object) -> bool:  # the source is where it came from, not what it is
        return isinstance(other, TowerBases) and (self.bases, self.pitch_deg, self.roll_deg) == (
            other.bases, other.pitch_deg, other.roll_deg)

    def __hash__(self) -> int:
        return hash((self.bases, self.pitch_deg, self.roll_deg))

    def with_taught(self, base: int, level: int, counts: Mapping[str, int]) -> TowerBases:
        """These bases with one level of `base` (1..3) taught (level 1 = bottom .. 3 = top).

        A computed base becomes a taught one; its other levels start as copies
        of this one until they are taught too.
        """
        if base not in (1, 2, 3) or level not in (1, 2, 3):
            raise HanoiError(f"teach: expected base 1..3 and level 1..3, got base {base!r}, level {level!r}")
        old = self.bases[base - 1]
        levels = list(old.levels) if isinstance(old, TaughtBase) else [_counts(counts)] * 3
        levels[level - 1] = _counts(counts)
        above = old.above if isinstance(old, TaughtBase) else None
        out = list(self.bases)
        out[base - 1] = TaughtBase(tuple(levels), above)
        return TowerBases(three(out), self.pitch_deg, self.roll_deg, self.source)


def default_bases(scene: SceneConfig) -> TowerBases:
    """The simulator's bases (the scene's world coordinates), computed through IK."""
    return TowerBases(three([ComputedBase(x, y) for x, y in scene.tower_bases_world_cm]))


@dataclass(frozen=True)
class HanoiPositions:
    """Every target of a run, in encoder counts B..F, indexed [base - 1][level - 1]."""

    grip: tuple[tuple[dict[str, int], ...], ...]
    place: tuple[tuple[dict[str, int], ...], ...]
    clear: tuple[dict[str, int], ...]


def grip_height_cm(scene: SceneConfig, level: int) -> float:
    """Tool height that grips a block at `level` (1 = on the table) by the middle of its peg.

    >>> from rhino.config.sections import SceneConfig
    >>> round(grip_height_cm(SceneConfig(), 2), 2)   # 3.8 + 3.8 + 1.0
    8.6
    """
    return (level - 1) * scene.block_size_cm + scene.block_size_cm + scene.peg_height_cm / 2


def clear_height_cm(scene: SceneConfig, stack_blocks: int) -> float:
    """Tool height that carries a gripped block `CLEARANCE_CM` above a stack of `stack_blocks`.

    >>> from rhino.config.sections import SceneConfig
    >>> round(clear_height_cm(SceneConfig(), 2), 2)   # 4.8 (grip on the table) + 2 * 3.8 + 3.0
    15.4
    """
    return grip_height_cm(scene, 1) + stack_blocks * scene.block_size_cm + CLEARANCE_CM


def place_height_cm(scene: SceneConfig, level: int) -> float:
    """Tool height that releases a block at `level`: a little above its grip height (it drops).

    >>> from rhino.config.sections import SceneConfig
    >>> round(place_height_cm(SceneConfig(), 1), 2)   # 4.8 + 0.5
    5.3
    """
    return grip_height_cm(scene, level) + RELEASE_LIFT_CM


def block_reach_cm(scene: SceneConfig) -> float:
    """How far from its base's point a block on it may reach: half its diagonal (it may
    stand turned) and the tolerance it may be set down off the base by.

    >>> from rhino.config.sections import SceneConfig
    >>> round(block_reach_cm(SceneConfig()), 2)   # 3.8 / sqrt(2) + 1.5
    4.19
    """
    return scene.block_size_cm / math.sqrt(2) + scene.base_tolerance_cm


def base_spacing_cm(scene: SceneConfig) -> float:
    """The least distance between two tower bases: two blocks side by side never touch.

    >>> from rhino.config.sections import SceneConfig
    >>> round(base_spacing_cm(SceneConfig()), 2)
    8.37
    """
    return 2 * block_reach_cm(scene)


def _base_xy(arm: Arm, base: TaughtBase | ComputedBase, number: int) -> tuple[float, float]:
    if isinstance(base, ComputedBase):
        return (base.x_cm, base.y_cm)
    try:  # a taught base stands where its bottom level's grip is
        x, y, _ = arm.fk(arm.angles(dict(base.levels[0]))).position_world_cm
    except RhinoError as exc:
        raise HanoiError(f"base {number} bottom: the taught counts are no pose of the arm: {exc}") from None
    return (x, y)


def check_base_layout(bases: TowerBases, config: RobotConfig) -> None:
    """Refuse (HanoiError) bases whose blocks would touch, or a base on the robot's own base.

    Two bases closer than `base_spacing_cm` put their blocks into each other (the
    run collides at the first place there); a block's footprint must stay off the
    robot's base (LinkShapes' square around the waist axis), where no tower stands.

    >>> from rhino.config import load_default_config
    >>> cfg = load_default_config()
    >>> check_base_layout(default_bases(cfg.scene), cfg)
    >>> near = TowerBases((ComputedBase(41.0, -4.0), ComputedBase(41.0, -2.6), ComputedBase(41.0, 26.0)))
    >>> check_base_layout(near, cfg)
    Traceback (most recent call last):
    ...
    rhino.tasks.hanoi.HanoiError: base 1 and base 2 are 1.4 cm apart; expected at least 8.4 cm (two 3.8 cm blocks, each turned and set down up to 1.5 cm off its base, never touch): move one of them
    """
    arm, scene = Arm(config), config.scene
    points = [_base_xy(arm, base, number) for number, base in enumerate(bases.bases, start=1)]
    spacing = base_spacing_cm(scene)
    for i in range(len(points)):
        for j in range(i + 1, len(points)):
            d = math.dist(points[i], points[j])
            if d < spacing:
                raise HanoiError(
                    f"base {i + 1} and base {j + 1} are {d:.1f} cm apart; expected at least {spacing:.1f} cm "
                    f"(two {scene.block_size_cm:g} cm blocks, each turned and set down up to "
                    f"{scene.base_tolerance_cm:g} cm off its base, never touch): move one of them")
    half_side = LinkShapes().base_side_cm / 2
    ax, ay, _ = config.base_origin_cm
    reach = block_reach_cm(scene)
    for number, (x, y) in enumerate(points, start=1):
        # The distance from the base's point to the robot's base square (0 inside it).
        gap = math.hypot(max(abs(x - ax) - half_side, 0.0), max(abs(y - ay) - half_side, 0.0))
        if gap < reach:
            raise HanoiError(
                f"base {number} at ({x:.1f}, {y:.1f}) cm puts its blocks on the robot's base (a "
                f"{2 * half_side:g} cm square around the waist axis at ({ax:g}, {ay:g}) cm); expected a base "
                f"at least {reach:.1f} cm outside that square")


def _taught_counts(arm: Arm, counts: Counts, what: str) -> dict[str, int]:
    """A taught position's counts, or HanoiError if they put a joint beyond its limit."""
    try:
        problems = arm.limit_problems(arm.angles(dict(counts)))
    except RhinoError as exc:
        problems = [str(exc)]
    if problems:
        raise HanoiError(f"{what}: the taught counts cannot be reached: {'; '.join(problems)}")
    return dict(counts)


def _ik_counts(arm: Arm, xyz: tuple[float, float, float], pitch: float, roll: float, what: str) -> dict[str, int]:
    try:
        angles = arm.ik(*xyz, pitch, roll).solution.angles_deg
    except RhinoError as exc:
        x, y, z = xyz
        raise HanoiError(f"{what} at ({x:.1f}, {y:.1f}, {z:.1f}) cm cannot be reached: {exc}") from None
    counts = arm.counts(angles)
    return {m: counts[m] for m in JOINT_MOTORS}


def resolve_positions(bases: TowerBases, config: RobotConfig, block_count: int) -> HanoiPositions:
    """All targets for a run of `block_count` blocks; HanoiError names the base and level that fail."""
    check_base_layout(bases, config)
    arm = Arm(config)
    scene = config.scene
    grip, place, clear = [], [], []
    for number, base in enumerate(bases.bases, start=1):
        if isinstance(base, ComputedBase):
            xy = (base.x_cm, base.y_cm)
            p, r = bases.pitch_deg, bases.roll_deg
            g = tuple(_ik_counts(arm, (*xy, grip_height_cm(scene, k)), p, r, f"base {number} level {k}")
                      for k in range(1, block_count + 1))
            pl = tuple(
                _ik_counts(arm, (*xy, place_height_cm(scene, k)), p, r, f"base {number} level {k}")
                for k in range(1, block_count + 1))
            z_clear = clear_height_cm(scene, block_count - 1)
            c = _ik_counts(arm, (*xy, z_clear), p, r, f"above base {number}")
        else:
            if block_count > len(base.levels):
                raise HanoiError(
                    f"base {number} has {len(base.levels)} taught levels ({', '.join(LEVEL_NAMES)}); "
                    f"{block_count} blocks need {block_count}: use computed bases or fewer blocks"
                )
            g = tuple(_taught_counts(arm, c, f"base {number} {LEVEL_NAMES[k]}")
                      for k, c in enumerate(base.levels[:block_count]))
            pl = g
            if base.above is not None:
                c = _taught_counts(arm, base.above, f"above base {number}")
            else:
                # No taught clear position: straight up from the taught bottom level.
                pose = arm.fk(arm.angles(dict(base.levels[0])))
                x, y, z = pose.position_world_cm
                z_clear = z + (block_count - 1) * scene.block_size_cm + CLEARANCE_CM
                c = _ik_counts(arm, (x, y, z_clear), pose.pitch_deg, pose.roll_deg,
                               f"above base {number} (teach `above` for this base)")
        grip.append(g)
        place.append(pl)
        clear.append(c)
    return HanoiPositions(tuple(grip), tuple(place), tuple(clear))


# ---------------------------------------------------------------- files
def _counts_toml(counts: Counts) -> str:
    return "{ " + ", ".join(f"{m} = {n}" for m, n in counts) + " }"


def bases_to_toml(bases: TowerBases) -> str:
    lines = [
        "# rhino-lab Tower of Hanoi bases (lab 2). Each [baseN] is either computed,",
        "# x_cm and y_cm (world cm, through IK), or taught: the encoder counts B..F with",
        "# the gripper on the peg of the bottom, middle and top block (optional: above).",
        f"pitch_deg = {bases.pitch_deg!r}",
        f"roll_deg = {bases.roll_deg!r}",
    ]
    for number, base in enumerate(bases.bases, start=1):
        lines += ["", f"[base{number}]"]
        if isinstance(base, ComputedBase):
            lines += [f"x_cm = {base.x_cm!r}", f"y_cm = {base.y_cm!r}"]
        else:
            lines += [f"{name} = {_counts_toml(c)}" for name, c in zip(LEVEL_NAMES, base.levels, strict=True)]
            if base.above is not None:
                lines.append(f"above = {_counts_toml(base.above)}")
    return "\n".join(lines) + "\n"


def _number(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise HanoiError(f"{where}: expected a number, got {value!r}")
    return float(value)


def _parse_counts(value: object, where: str) -> Counts:
    expected = "a table of whole counts for B, C, D, E and F, like { B = 0, C = 10, D = -20, E = 30, F = 5 }"
    if not isinstance(value, dict):
        raise HanoiError(f"{where}: expected {expected}, got {value!r}")
    missing = [m for m in JOINT_MOTORS if m not in value]
    extra = [k for k in value if k not in JOINT_MOTORS]
    if missing or extra:
        what = f"missing {', '.join(missing)}" if missing else f"unknown {', '.join(extra)}"
        raise HanoiError(f"{where}: {what}: expected {expected}")
    for m in JOINT_MOTORS:
        n = value[m]
        if isinstance(n, bool) or not isinstance(n, int):
            raise HanoiError(f"{where}.{m}: expected a whole number of counts, got {n!r}")
    return _counts(value)


def parse_bases(text: str, source: str = "<bases>") -> TowerBases:
    """Read tower bases; an error names the file, the key and what was expected."""
    data = parse_toml(text, source, "tower bases: [base1], [base2], [base3] tables", HanoiError)
    pitch = _number(data.get("pitch_deg", 0.0), f"{source}: pitch_deg")
    roll = _number(data.get("roll_deg", 0.0), f"{source}: roll_deg")
    unknown = sorted(k for k in data if k not in ("pitch_deg", "roll_deg", "base1", "base2", "base3"))
    if unknown:
        raise HanoiError(f"{source}: unknown key {', '.join(unknown)}: expected [base1], [base2], [base3], "
                         "pitch_deg, roll_deg")
    bases: list[TaughtBase | ComputedBase] = []
    for number in (1, 2, 3):
        key = f"base{number}"
        where = f"{source}: {key}"
        table = data.get(key)
        if not isinstance(table, dict):
            raise HanoiError(f"{where}: expected a [{key}] table with x_cm and y_cm, or bottom, middle and top "
                             f"counts; got {table!r}")
        if "x_cm" in table or "y_cm" in table:
            extra = sorted(set(table) - {"x_cm", "y_cm"})
            if extra:
                raise HanoiError(f"{where}: a computed base takes only x_cm and y_cm, not {', '.join(extra)}")
            if "x_cm" not in table or "y_cm" not in table:
                raise HanoiError(f"{where}: a computed base needs both x_cm and y_cm (world cm)")
            bases.append(ComputedBase(_number(table["x_cm"], f"{where}.x_cm"), _number(table["y_cm"], f"{where}.y_cm")))
            continue
        extra = sorted(set(table) - {*LEVEL_NAMES, "above"})
        if extra:
            raise HanoiError(f"{where}: unknown key {', '.join(extra)}: expected bottom, middle, top, above")
        missing = [name for name in LEVEL_NAMES if name not in table]
        if missing:
            raise HanoiError(f"{where}: missing {', '.join(missing)}: a taught base needs the bottom, middle and "
                             "top counts (or x_cm and y_cm for a computed one)")
        levels = tuple(_parse_counts(table[name], f"{where}.{name}") for name in LEVEL_NAMES)
        above = _parse_counts(table["above"], f"{where}.above") if "above" in table else None
        bases.append(TaughtBase(levels, above))
    return TowerBases(three(bases), pitch, roll, source)


def load_bases(path: str | Path) -> TowerBases:
    text = read_text_file(path, "the tower bases", "a TOML tower bases file", HanoiError)
    return parse_bases(text, str(path))


def save_bases(bases: TowerBases, path: str | Path) -> None:
    """Save atomically: the old file stays whole until the new one is complete."""
    save_text_file(path, bases_to_toml(bases), "the tower bases", HanoiError)
